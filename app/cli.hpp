#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "app/config.hpp"

namespace tandem::app {

// `tandem run` options; every override is optional and, when given, replaces the config value.
struct RunOptions {
  std::string config_path;
  std::optional<double> duration_s;
  std::optional<std::string> task;
  std::optional<std::uint64_t> seed;
  std::optional<ControlMode> mode;
  std::optional<std::string> log_path;
  std::optional<std::string> leader_trial;
  std::string summary_json_path;
  bool realtime = false;
  bool quiet = false;  // no live status line
};

// `tandem ctl`: one operator command to a running firmware's control socket.
struct CtlOptions {
  std::string command;      // arm, disarm, reset, estop, status
  std::string socket_path;  // --socket, or operator.socket_path of --config, or the default
};

enum class Command { run, check_config, ctl, help };

struct ParsedArgs {
  Command command = Command::help;
  RunOptions run;
  std::string check_path;
  CtlOptions ctl;
  std::string error;  // non-empty: name of the argument and what was expected
};

ParsedArgs parse_args(const std::vector<std::string>& args);  // args without argv[0]
const char* usage();

// Applies the overrides and re-runs the cross-field checks; errors name the option.
void apply_overrides(const RunOptions& opt, Config& c, std::vector<std::string>& errors);

}  // namespace tandem::app
