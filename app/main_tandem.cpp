// The production firmware: `tandem run --config FILE ...`, `tandem check-config FILE`,
// `tandem ctl ...`. It contains the real backends only (socketcan); the same firmware with the
// simulated robot is tandem-sim (app/sim/main_tandem_sim.cpp).
#include <iostream>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/socketcan_backend.hpp"

int main(int argc, char** argv) {
  tandem::app::register_socketcan_backend();
  std::vector<std::string> args(argv + 1, argv + argc);
  return tandem::app::main_command(args, std::cout, std::cerr);
}
