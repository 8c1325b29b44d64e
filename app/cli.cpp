#include "app/cli.hpp"

#include <cmath>

namespace tandem::app {

const char* usage() {
  return "usage:\n"
         "  tandem run --config FILE [--duration S|plan] [--task NAME] [--seed N]\n"
         "             [--mode follow|intent|preview] [--leader-trial FILE.csv] [--log FILE]\n"
         "             [--summary-json FILE] [--realtime] [--quiet]\n"
         "  tandem check-config FILE\n"
         "  tandem ctl [--socket PATH | --config FILE] arm|disarm|reset|estop|status\n"
         "  tandem help\n"
         "tandem is the production firmware (backend socketcan); tandem-sim takes the same\n"
         "commands and also runs the simulated robot (backend sim, e.g. config/sim.yaml).\n";
}

namespace {

bool parse_double(const std::string& s, double& out) {
  std::size_t used = 0;
  try {
    out = std::stod(s, &used);
  } catch (...) {
    return false;
  }
  return used == s.size() && std::isfinite(out);
}

bool parse_u64(const std::string& s, std::uint64_t& out) {
  if (s.empty() || s[0] == '-' || s[0] == '+' || s[0] == ' ') return false;
  std::size_t used = 0;
  try {
    out = std::stoull(s, &used, 10);
  } catch (...) {
    return false;
  }
  return used == s.size();
}

}  // namespace

ParsedArgs parse_args(const std::vector<std::string>& args) {
  ParsedArgs p;
  if (args.empty()) {
    p.error = "missing command: expected run, check-config, ctl or help";
    return p;
  }
  const std::string& cmd = args[0];
  if (cmd == "help" || cmd == "--help" || cmd == "-h") {
    p.command = Command::help;
    return p;
  }
  if (cmd == "check-config") {
    p.command = Command::check_config;
    if (args.size() != 2) {
      p.error = "check-config: expected exactly one argument FILE";
      return p;
    }
    p.check_path = args[1];
    return p;
  }
  if (cmd == "ctl") {
    p.command = Command::ctl;
    std::string config_path;
    for (std::size_t i = 1; i < args.size(); ++i) {
      const std::string& a = args[i];
      if (a == "--socket" || a == "--config") {
        if (i + 1 >= args.size()) {
          p.error = "ctl: " + a + " expects a value";
          return p;
        }
        (a == "--socket" ? p.ctl.socket_path : config_path) = args[++i];
      } else if (a == "arm" || a == "disarm" || a == "reset" || a == "estop" || a == "status") {
        if (!p.ctl.command.empty()) {
          p.error = "ctl: expected one command, got '" + p.ctl.command + "' and '" + a + "'";
          return p;
        }
        p.ctl.command = a;
      } else {
        p.error = "ctl: unknown argument '" + a +
                  "': expected arm, disarm, reset, estop, status, "
                  "--socket PATH or --config FILE";
        return p;
      }
    }
    if (p.ctl.command.empty()) {
      p.error = "ctl: missing command: expected arm, disarm, reset, estop or status";
    } else if (!config_path.empty() && !p.ctl.socket_path.empty()) {
      p.error = "ctl: expected --socket or --config, not both";
    } else if (!config_path.empty()) {
      const ConfigResult r = load_config_file(config_path);
      if (!r.ok()) {
        p.error = "ctl: --config " + r.errors[0];
      } else if (r.config.operator_input.input != OperatorKind::socket) {
        p.error = "ctl: --config " + config_path + ": 'operator.input' is " +
                  to_string(r.config.operator_input.input) + ", expected socket";
      } else {
        p.ctl.socket_path = r.config.operator_input.socket_path;
      }
    } else if (p.ctl.socket_path.empty()) {
      p.ctl.socket_path = OperatorConfig{}.socket_path;
    }
    return p;
  }
  if (cmd != "run") {
    p.error = "unknown command '" + cmd + "': expected run, check-config, ctl or help";
    return p;
  }
  p.command = Command::run;
  RunOptions& o = p.run;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    const bool flag = a == "--realtime" || a == "--quiet";
    if (flag) {
      (a == "--realtime" ? o.realtime : o.quiet) = true;
      continue;
    }
    static const char* const kValued[] = {"--config", "--duration", "--task", "--seed",
                                          "--mode",   "--log",      "--summary-json",
                                          "--leader-trial"};
    bool known = false;
    for (const char* k : kValued) known = known || a == k;
    if (!known) {
      p.error = "unknown option '" + a +
                "': expected one of --config, --duration, --task, --seed, --mode, --leader-trial, "
                "--log, --summary-json, --realtime, --quiet";
      return p;
    }
    if (i + 1 >= args.size()) {
      p.error = "option " + a + ": expected a value after it";
      return p;
    }
    const std::string& v = args[++i];
    if (a == "--config") {
      o.config_path = v;
    } else if (a == "--duration") {
      double d = 0;
      if (v == "plan") {
        d = kDurationPlan;
      } else if (!parse_double(v, d) || d < 0 || d > 86400) {
        p.error =
            "option --duration: expected seconds in [0, 86400] (0 = until SIGINT/SIGTERM) or "
            "plan (the task's whole plan), got '" +
            v + "'";
        return p;
      }
      o.duration_s = d;
    } else if (a == "--task") {
      if (v.empty()) {
        p.error = "option --task: expected a task name, got ''";
        return p;
      }
      o.task = v;
    } else if (a == "--seed") {
      std::uint64_t s = 0;
      if (!parse_u64(v, s)) {
        p.error = "option --seed: expected an unsigned integer, got '" + v + "'";
        return p;
      }
      o.seed = s;
    } else if (a == "--mode") {
      if (v == "follow") {
        o.mode = ControlMode::follow;
      } else if (v == "intent") {
        o.mode = ControlMode::intent;
      } else if (v == "preview") {
        o.mode = ControlMode::preview;
      } else {
        p.error = "option --mode: expected follow, intent or preview, got '" + v + "'";
        return p;
      }
    } else if (a == "--leader-trial") {
      if (v.empty()) {
        p.error = "option --leader-trial: expected a trial CSV file (t_s,x_m,y_m,z_m), got ''";
        return p;
      }
      o.leader_trial = v;
    } else if (a == "--log") {
      o.log_path = v;
    } else {
      o.summary_json_path = v;
    }
  }
  if (o.config_path.empty()) p.error = "run: missing --config FILE (expected e.g. config/sim.yaml)";
  return p;
}

void apply_overrides(const RunOptions& opt, Config& c, std::vector<std::string>& errors) {
  if (opt.duration_s) c.sim.duration_s = *opt.duration_s;
  if (opt.task) c.sim.task = *opt.task;
  if (opt.seed) c.sim.seed = *opt.seed;
  if (opt.mode) c.control.mode = *opt.mode;
  if (opt.log_path) c.telemetry.log_path = *opt.log_path;
  if (opt.leader_trial) c.sim.leader_trial = *opt.leader_trial;
  if (opt.realtime) {
    if (c.loop.realtime == RealtimePolicy::off) c.loop.realtime = RealtimePolicy::best_effort;
    // A real-time run must never stall the loop on the logger.
    c.telemetry.on_full = OnRingFull::drop;
  }
  validate_cross_fields(c, errors);
}

}  // namespace tandem::app
