// The firmware linked with the simulated robot: `tandem-sim run --config config/sim.yaml ...`
// (lockstep or --realtime), and every command of `tandem` with the same arguments. The
// production binary `tandem` has the same commands without the simulation.
#include <iostream>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/sim/sim_backend.hpp"

int main(int argc, char** argv) {
  tandem::app::register_sim_backends();
  std::vector<std::string> args(argv + 1, argv + argc);
  return tandem::app::main_command(args, std::cout, std::cerr);
}
