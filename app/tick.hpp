#pragma once
#include <atomic>
#include <cstdint>

#include "app/metrics.hpp"
#include "app/runner.hpp"
#include "app/telemetry.hpp"
#include "control/controller.hpp"
#include "control/safety_monitor.hpp"
#include "control/state_estimator.hpp"
#include "estimator/guarded_predictor.hpp"
#include "estimator/predictor.hpp"
#include "hal/arm_joints.hpp"
#include "hal/clock.hpp"
#include "hal/wheel_base.hpp"

namespace tandem::app {

// Where the run's "true" team velocity comes from when something knows it (the simulator's
// leader); the firmware alone only has its own estimate. Called on the loop thread.
class ReferenceVelocity {
 public:
  virtual ~ReferenceVelocity() = default;
  virtual ctrl::Vec3 velocity_mps() const = 0;  // world frame, the table centre
  // The same point in the base frame: where it is relative to the base origin now, and its
  // intended (vx, vy). What the base-velocity metric compares the base's motion at that point to.
  struct InBase {
    double x_m = 0, y_m = 0;
    double vx_mps = 0, vy_mps = 0;
  };
  virtual InBase in_base_frame() const = 0;
};

inline constexpr const char* kWatchdogFault = "watchdog_trip";

struct TickSettings {
  std::uint64_t duration_ticks = 0;  // request a safe stop after this many ticks; 0 = never
  bool auto_start = true;            // ready -> running as soon as every check passes
  // After a completed stop or a fault, keep commanding the stopped state this long before the
  // run ends.
  int linger_ticks = 100;
};

struct TickMetrics {
  RmsAccumulator interaction_force_n;  // per running tick: sum of both arms' force magnitudes
  RmsAccumulator base_velocity_error_mps;
  PredictionScorer prediction;
  std::uint64_t running_ticks = 0;
  std::uint64_t intent_ticks = 0;  // feed-forward used
};

// One tick: HAL read -> state estimation -> window push -> intent prediction (50 steps) ->
// control law -> safety -> HAL write -> telemetry row. compute() is the whole behaviour as a
// function of the sensor frame and the object's state, so tests drive it without any HAL.
class ControlTick final : public Periodic {
 public:
  ControlTick(hal::Clock& clock, hal::ArmJoints& arms, hal::WheelBase& base,
              ctrl::StateEstimator& estimator, est::Predictor* predictor,
              ctrl::Controller& controller, ctrl::SafetyMonitor& safety,
              const TickSettings& settings);

  // Optional wiring (set-up only).
  void set_telemetry(TelemetryLogger* log) { log_ = log; }
  void set_reference(const ReferenceVelocity* ref) { reference_ = ref; }
  // The run-time guard inside (or under) `predictor`, whose state goes into the telemetry row.
  void set_guard(const est::GuardedPredictor* guard) { guard_ = guard; }
  void set_watchdog_flag(const std::atomic<bool>* tripped) { watchdog_tripped_ = tripped; }

  // Any thread, async-signal-safe (SIGINT/SIGTERM): safe stop on the next tick.
  void request_stop() { stop_requested_.store(true, std::memory_order_relaxed); }

  const ctrl::SafetyOutput& compute(const ctrl::SensorFrame& frame, const TickTiming& t);
  void step(const TickTiming& t) override;
  bool finished() const override { return finished_; }

  const ctrl::SensorFrame& last_frame() const { return frame_; }
  const TelemetryRow& last_row() const { return row_; }
  const est::Prediction& last_prediction() const { return prediction_; }
  int last_prediction_steps() const { return prediction_steps_; }
  const TickMetrics& metrics() const { return metrics_; }
  // For the status line on another thread: relaxed atomics, written once per tick.
  ctrl::SafetyState published_state() const {
    return static_cast<ctrl::SafetyState>(pub_state_.load(std::memory_order_relaxed));
  }
  float published_speed_mps() const { return pub_speed_.load(std::memory_order_relaxed); }
  float published_force_n() const { return pub_force_.load(std::memory_order_relaxed); }
  std::uint64_t hal_write_failures() const { return write_failures_; }

 private:
  void update_metrics(const ctrl::StateEstimate& e, const ctrl::ControlOutput& c);
  void fill_row(const TickTiming& t, const ctrl::StateEstimate& e, const ctrl::ControlOutput& c,
                const ctrl::SafetyOutput& s);

  hal::Clock& clock_;
  hal::ArmJoints& arms_;
  hal::WheelBase& base_;
  ctrl::StateEstimator& estimator_;
  est::Predictor* predictor_;
  ctrl::Controller& controller_;
  ctrl::SafetyMonitor& safety_;
  TickSettings settings_;
  TelemetryLogger* log_ = nullptr;
  const ReferenceVelocity* reference_ = nullptr;
  const est::GuardedPredictor* guard_ = nullptr;
  const std::atomic<bool>* watchdog_tripped_ = nullptr;
  std::atomic<bool> stop_requested_{false};
  std::atomic<std::uint8_t> pub_state_{0};
  std::atomic<float> pub_speed_{0.0f};
  std::atomic<float> pub_force_{0.0f};

  ctrl::SensorFrame frame_{};
  est::Prediction prediction_{};
  int prediction_steps_ = 0;
  TelemetryRow row_{};
  TickMetrics metrics_{};
  bool stop_sent_ = false;
  bool watchdog_seen_ = false;
  bool finished_ = false;
  int stopped_ticks_ = 0;
  std::uint64_t write_failures_ = 0;
};

}  // namespace tandem::app
