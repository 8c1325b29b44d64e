#include "app/commands.hpp"

#include <csignal>
#include <cstdio>
#include <ostream>
#include <thread>

#include "app/arm_config.hpp"
#include "app/canopen_config.hpp"
#include "app/config.hpp"
#include "app/realtime.hpp"
#include "app/service_notify.hpp"
#include "app/system.hpp"
#include "hal/ctl_socket/control_socket.hpp"

namespace tandem::app {

namespace {

// The signal handler may only touch lock-free atomics.
std::atomic<bool> g_signal_stop{false};
std::atomic<ControlTick*> g_tick{nullptr};

extern "C" void on_signal(int) {
  g_signal_stop.store(true, std::memory_order_relaxed);
  if (ControlTick* t = g_tick.load(std::memory_order_relaxed)) t->request_stop();
}

class SignalScope {
 public:
  explicit SignalScope(ControlTick& tick) {
    g_signal_stop.store(false);
    g_tick.store(&tick);
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~SignalScope() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
    g_tick.store(nullptr);
  }

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

// Prints one status line per period from its own thread, reading only what the loop publishes
// through atomics (tick counter) and the logger's counters; never touches the loop's state.
class StatusLine {
 public:
  StatusLine(const Runner& runner, const ControlTick& tick, const TelemetryLogger& log,
             double period_s, double tick_s, std::FILE* out)
      : runner_(runner), tick_(tick), log_(log), period_s_(period_s), tick_s_(tick_s), out_(out) {}
  void start() {
    if (period_s_ <= 0) return;
    thread_ = std::thread([this] {
      PosixClock clock;
      std::int64_t next = clock.now_ns();
      const auto step = static_cast<std::int64_t>(period_s_ * 1e9);
      while (!stop_.load()) {
        next += step;
        while (!stop_.load() && clock.now_ns() < next) clock.sleep_until_ns(clock.now_ns() + 20'000'000);
        const std::uint64_t ticks = runner_.tick_counter().load(std::memory_order_relaxed);
        std::fprintf(out_,
                     "\r[tandem] t=%8.2f s  %-9s  base %.2f m/s  force %5.1f N  log %llu (dropped %llu)   ",
                     static_cast<double>(ticks) * tick_s_, ctrl::to_string(tick_.published_state()),
                     static_cast<double>(tick_.published_speed_mps()),
                     static_cast<double>(tick_.published_force_n()),
                     static_cast<unsigned long long>(log_.written()),
                     static_cast<unsigned long long>(log_.dropped()));
        std::fflush(out_);
        printed_ = true;
      }
    });
  }
  void stop() {
    if (!thread_.joinable()) return;
    stop_.store(true);
    thread_.join();
    if (printed_) std::fputc('\n', out_);
  }
  ~StatusLine() { stop(); }

 private:
  const Runner& runner_;
  const ControlTick& tick_;
  const TelemetryLogger& log_;
  double period_s_;
  double tick_s_;
  std::FILE* out_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  bool printed_ = false;
};

}  // namespace

int check_config_command(const std::string& path, std::ostream& out, std::ostream& err) {
  const ConfigResult r = load_config_file(path);
  if (!r.ok()) {
    for (const auto& e : r.errors) err << e << "\n";
    err << path << ": " << r.errors.size() << " error(s)\n";
    return 2;
  }
  out << path << ": ok (backend " << to_string(r.config.backend) << ", task " << r.config.sim.task
      << ", mode " << ctrl::to_string(r.config.control.mode) << ")\n";
  // Every bus the configuration drives, as the validation judged it (it refuses > 70 %).
  const Config& c = r.config;
  const canopen::BusLoad load = wheel_bus_load(c);
  char line[256];
  std::snprintf(line, sizeof line,
                "bus %s: %zu wheel drives%s, %.0f frames/s, %.1f %% of %d kbit/s worst case "
                "(limit %.0f %%)\n",
                c.backend == Backend::socketcan ? c.can.interface.c_str() : "(simulated)",
                c.can.node_ids.size(), c.operator_input.panel_node_id != 0 ? " + panel" : "",
                load.frames_per_s, load.share * 100, c.can.bitrate_kbps,
                canopen::kMaxBusLoadShare * 100);
  out << line;
  for (const ArmBus& b : arm_buses(c)) {
    std::snprintf(line, sizeof line,
                  "bus %s: %d joint drives (%s, %s), %.0f frames/s, %.1f %% of %d kbit/s worst "
                  "case (limit %.0f %%)\n",
                  b.interface.c_str(), b.drives,
                  b.arm[0] && b.arm[1] ? "both arms" : (b.arm[0] ? "left arm" : "right arm"),
                  c.arms.mode == canopen::JointMode::torque ? "cyclic synchronous torque"
                                                            : "cyclic synchronous position",
                  b.load.frames_per_s, b.load.share * 100, c.arms.bitrate_kbps,
                  canopen::kMaxBusLoadShare * 100);
    out << line;
  }
  return 0;
}

int ctl_command(const CtlOptions& opt, std::ostream& out, std::ostream& err) {
  std::string reply, error;
  if (!ctlsock::request(opt.socket_path, opt.command, reply, error)) {
    err << "tandem ctl: " << error << "\n";
    return 3;
  }
  const bool ok = reply.rfind("ok ", 0) == 0;
  const bool refused = reply.rfind("refused ", 0) == 0;
  (ok || refused ? out : err) << reply << "\n";
  return ok ? 0 : refused ? 1 : 3;
}

int run_command(const RunOptions& opt, std::ostream& out, std::ostream& err) {
  ConfigResult r = load_config_file(opt.config_path);
  if (r.ok()) apply_overrides(opt, r.config, r.errors);
  if (!r.ok()) {
    for (const auto& e : r.errors) err << e << "\n";
    return 2;
  }
  std::string error;
  std::unique_ptr<System> sys = System::create(r.config, opt.realtime, error);
  if (!sys) {
    err << "tandem: " << error << "\n";
    return 1;
  }
  if (!sys->start(error)) {
    err << "tandem: start-up failed: " << error << "\n";
    sys->finish();
    return 1;
  }
  err << "tandem: model " << sys->model_description() << ", " << sys->duration_ticks()
      << " ticks planned, " << (sys->backend().lockstep() ? "lockstep" : "real time");
  if (!r.config.sim.leader_trial.empty()) err << ", leader trial " << r.config.sim.leader_trial;
  err << "\n";

  SignalScope signals(sys->tick());
  const double tick_s = static_cast<double>(r.config.loop.period_ns) * 1e-9;
  const double status_s = opt.quiet ? 0.0 : r.config.telemetry.status_period_s;
  StatusLine status(sys->runner(), sys->tick(), sys->telemetry(), status_s, tick_s, stderr);
  status.start();  // before the real-time settings so it does not inherit SCHED_FIFO
  ServiceNotifier service(sys->runner().tick_counter(),
                          sys->watchdog() != nullptr ? &sys->watchdog()->tripped_flag() : nullptr);
  service.start();  // under systemd: READY=1 after the first tick, WATCHDOG=1 while healthy

  // Applied on this thread, which runs the loop; said once, then continue or refuse.
  RealtimeReport rt;
  if (opt.realtime || r.config.loop.realtime != RealtimePolicy::off) {
    rt = apply_realtime(r.config.loop);
    for (const auto& f : rt.failed) err << "tandem: real-time setting not applied: " << f << "\n";
    if (!rt.ok) {
      service.stop();
      status.stop();
      err << "tandem: refusing to start: loop.realtime is required\n";
      sys->finish();
      return 1;
    }
  }
  std::atomic<bool> never{false};
  sys->run(never);
  service.stop();
  status.stop();
  sys->finish();

  RunSummary s = sys->summary();
  s.realtime_applied = rt.applied;
  s.realtime_failed = rt.failed;
  s.stopped_by_signal = g_signal_stop.load();
  if (!r.config.sim.leader_trial.empty()) {
    // The task's plan is not what the leader did: name the recording instead.
    s.task = "recorded";
    s.leader_trial = r.config.sim.leader_trial;
  }
  out << to_text(s);
  if (!opt.summary_json_path.empty()) {
    const std::string e = write_text_file(opt.summary_json_path, to_json(s));
    if (!e.empty()) {
      err << "tandem: " << e << "\n";
      return 1;
    }
  }
  return s.safety_state == "fault" ? 1 : 0;
}

int main_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  const ParsedArgs p = parse_args(args);
  if (!p.error.empty()) {
    err << "tandem: " << p.error << "\n" << usage();
    return 2;
  }
  switch (p.command) {
    case Command::help: out << usage(); return 0;
    case Command::check_config: return check_config_command(p.check_path, out, err);
    case Command::run: return run_command(p.run, out, err);
    case Command::ctl:
      return ctl_command(p.ctl, out, err);
  }
  return 2;
}

}  // namespace tandem::app
