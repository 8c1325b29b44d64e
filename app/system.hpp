#pragma once
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "app/backend.hpp"
#include "app/config.hpp"
#include "app/posix_clock.hpp"
#include "app/predictor_factory.hpp"
#include "app/runner.hpp"
#include "app/summary.hpp"
#include "app/telemetry.hpp"
#include "app/tick.hpp"
#include "app/watchdog.hpp"
#include "app/watchdog_device.hpp"
#include "control/controller.hpp"
#include "control/safety_monitor.hpp"
#include "control/state_estimator.hpp"
#include "hal/ctl_socket/control_socket.hpp"
#include "hal/operator_input.hpp"

namespace tandem::app {

// Called on the loop thread before each tick (after the backend's own before_tick): tests use
// it to inject faults at a chosen tick, e.g. a NaN joint reading or a stalled loop.
class TickHook {
 public:
  virtual ~TickHook() = default;
  virtual void before_tick(const TickTiming& t) = 0;
};

// Everything one run owns, built once at start-up in dependency order (all allocation happens
// here): backend, state estimator, predictor, controller, safety monitor, tick, runner,
// telemetry and watchdog. The CLI and the closed-loop tests both drive a System.
class System final : private Periodic {
 public:
  static std::unique_ptr<System> create(const Config& config, bool realtime, std::string& error);
  ~System() override;

  // Blocking start-up: telemetry file and thread, then the backend (CANopen boot, SDO).
  bool start(std::string& error);
  // The loop, on the calling thread, until the tick finishes, `stop` is set or max_ticks().
  // The watchdog runs meanwhile (if enabled).
  void run(const std::atomic<bool>& stop);
  // After run(): watchdog stopped, drives disabled (backend shutdown), log flushed. Idempotent.
  void finish();
  RunSummary summary() const;

  void set_hook(TickHook* hook) { hook_ = hook; }
  const Config& config() const { return config_; }
  RobotBackend& backend() { return *backend_; }
  ControlTick& tick() { return *tick_; }
  const Runner& runner() const { return *runner_; }
  ctrl::SafetyMonitor& safety() { return *safety_; }
  ctrl::Controller& controller() { return *controller_; }
  est::Predictor* predictor() { return predictor_.predictor.get(); }
  // Swap in another predictor (tests: one that fails on purpose). Before start() only.
  void replace_predictor_for_test(est::Predictor* p);
  const TelemetryLogger& telemetry() const { return *log_; }
  const Watchdog* watchdog() const { return watchdog_.get(); }
  const DeviceWatchdog* device_watchdog() const { return device_watchdog_.get(); }
  hal::OperatorInput& operator_input() { return *operator_; }
  // The control socket when operator.input is socket (its path is live after start()).
  ctlsock::ControlSocket* control_socket() { return socket_.get(); }
  std::uint64_t max_ticks() const { return max_ticks_; }
  std::uint64_t duration_ticks() const { return duration_ticks_; }
  const std::string& model_description() const { return predictor_.model_description; }

 private:
  explicit System(const Config& config) : config_(config) {}
  void step(const TickTiming& t) override;
  bool finished() const override;
  void prepare() override;
  void build_tick(est::Predictor* predictor);

  Config config_;
  PosixClock wall_;
  std::unique_ptr<RobotBackend> backend_;
  std::unique_ptr<ctrl::StateEstimator> estimator_;
  PredictorBundle predictor_;
  std::unique_ptr<ctrl::Controller> controller_;
  std::unique_ptr<ctrl::SafetyMonitor> safety_;
  std::unique_ptr<ControlTick> tick_;
  std::unique_ptr<Runner> runner_;
  std::unique_ptr<TelemetryLogger> log_;
  std::unique_ptr<Watchdog> watchdog_;
  std::unique_ptr<DeviceWatchdog> device_watchdog_;  // after watchdog_: fed on its word
  std::unique_ptr<ctlsock::ControlSocket> socket_;   // operator.input socket
  std::unique_ptr<hal::OperatorInput> other_input_;  // the scripted operator, or panel + socket
  hal::OperatorInput* operator_ = nullptr;           // what the tick reads: one of the two
  TickHook* hook_ = nullptr;
  std::uint64_t duration_ticks_ = 0;
  std::uint64_t max_ticks_ = 0;
  int linger_ticks_ = 0;
  bool finished_run_ = false;
};

}  // namespace tandem::app
