#pragma once
// tandem-lab: one binary, one file per subcommand (synth, train, eval, fk). Each subcommand file
// registers itself with a static Registrar, so adding a subcommand touches no shared file.
#include <string>
#include <vector>

namespace tandem::lab {

// argv[0] is the subcommand name; returns the process exit code. Errors go to stderr.
using CommandFn = int (*)(int argc, char** argv);

struct Command {
  const char* name;
  const char* summary;  // one line for `tandem-lab --help`
  CommandFn run;
};

std::vector<Command>& commands();

struct Registrar {
  explicit Registrar(const Command& c) { commands().push_back(c); }
};

}  // namespace tandem::lab
