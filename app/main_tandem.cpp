// The firmware process: `tandem run --config FILE ...` and `tandem check-config FILE`.
#include <iostream>
#include <string>
#include <vector>

#include "app/commands.hpp"

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return tandem::app::main_command(args, std::cout, std::cerr);
}
