#pragma once
#include <iosfwd>
#include <string>
#include <vector>

#include "app/cli.hpp"

namespace tandem::app {

// Exit codes: 0 ok (also a run ended by SIGINT/SIGTERM after its safe stop), 1 the run ended
// in a fault or could not start, 2 bad arguments or config. `tandem ctl`: 0 accepted, 1 refused,
// 3 no answer (socket unreachable, loop not running).
int main_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int check_config_command(const std::string& path, std::ostream& out, std::ostream& err);
int run_command(const RunOptions& opt, std::ostream& out, std::ostream& err);
int ctl_command(const CtlOptions& opt, std::ostream& out, std::ostream& err);

}  // namespace tandem::app
