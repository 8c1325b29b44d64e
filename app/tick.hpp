#pragma once
#include <array>
#include <atomic>
#include <cstdint>

#include "app/interaction_metrics.hpp"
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
#include "hal/operator_input.hpp"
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
  // Everything else the metrics of a run compare with (the human's power, the true motion of
  // the base, the goal); what a real robot cannot measure.
  virtual InteractionTruth truth() const = 0;
  // The leader's intent for the table centre `ahead_s` from now, world frame, as a predictor
  // sample (vx, vy, vz, ax, ay, az): what a perfect prediction would say (predictor: oracle).
  virtual est::Sample intent_ahead(double ahead_s) const = 0;
};

inline constexpr const char* kWatchdogFault = "watchdog_trip";
inline constexpr const char* kOperatorEstop = "operator_estop";      // pressed or commanded
inline constexpr const char* kOperatorLost = "operator_input_lost";  // its device went away

struct TickSettings {
  std::uint64_t duration_ticks = 0;  // request a safe stop after this many ticks; 0 = never
  // A fault (or a completed stop) ends the run after the linger. Off for an operator who can
  // reset and re-arm (the control socket): then only the duration or a signal ends it.
  bool end_when_stopped = true;
  // After a completed stop or a fault, keep commanding the stopped state this long before the
  // run ends.
  int linger_ticks = 100;
};

// What the operator did over the run (accepted commands by kind, refusals) and the faults a
// reset cleared (kept so the summary loses nothing; fixed size, the oldest kept).
struct OperatorCounts {
  std::uint64_t arms = 0, disarms = 0, resets = 0, estops = 0, refused = 0;
};
inline constexpr int kMaxClearedFaults = 64;

struct TickMetrics {
  RmsAccumulator interaction_force_n;  // per running tick: sum of both arms' force magnitudes
  // The net horizontal force both grippers apply to the table: the drag the person has to
  // overcome, without the table's weight share and the arms' squeeze, which the sum of
  // magnitudes above carries and no controller can remove.
  RmsAccumulator planar_force_n;
  RmsAccumulator base_velocity_error_mps;
  PredictionScorer prediction;
  InteractionMetrics interaction;  // peak force and, with a reference, the ground-truth measures
  std::uint64_t running_ticks = 0;
  std::uint64_t intent_ticks = 0;  // feed-forward used
};

// One tick: HAL read -> state estimation -> window push -> intent prediction (50 steps) ->
// control law -> safety -> HAL write -> telemetry row. The drives are enabled only after an
// operator's arm command (hal/operator_input.hpp), accepted only in the monitor's ready state
// with the enable button held and no e-stop; disarm ramps to a stop and returns to ready,
// reset clears a latched fault (never arms), an e-stop is a fault. Without an operator input
// the robot never arms. compute() is the whole behaviour as a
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
  void set_operator(hal::OperatorInput* op) { operator_ = op; }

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
  const hal::OperatorStatus& operator_status() const { return op_status_; }
  const OperatorCounts& operator_counts() const { return op_counts_; }
  int cleared_fault_count() const { return cleared_count_; }
  const ctrl::FaultRecord& cleared_fault(int i) const {
    return cleared_[static_cast<std::size_t>(i)];
  }
  // For the status line on another thread: relaxed atomics, written once per tick.
  ctrl::SafetyState published_state() const {
    return static_cast<ctrl::SafetyState>(pub_state_.load(std::memory_order_relaxed));
  }
  float published_speed_mps() const { return pub_speed_.load(std::memory_order_relaxed); }
  float published_force_n() const { return pub_force_.load(std::memory_order_relaxed); }
  std::uint64_t hal_write_failures() const { return write_failures_; }

 private:
  void apply_operator(const TickTiming& t);
  void answer(bool accepted, const char* reason);
  void keep_faults();  // before a reset clears them
  void publish_operator(const ctrl::SafetyOutput& s, const TickTiming& t);
  void update_metrics(const ctrl::StateEstimate& e, const ctrl::ControlOutput& c,
                      const TickTiming& t);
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
  hal::OperatorInput* operator_ = nullptr;
  hal::OperatorInputs op_{};
  hal::Status op_read_ = hal::Status::ok;
  hal::OperatorStatus op_status_{};
  bool disarming_ = false;  // a disarm's stop runs; when it completes the monitor is reset
  OperatorCounts op_counts_{};
  std::array<ctrl::FaultRecord, kMaxClearedFaults> cleared_{};
  int cleared_count_ = 0;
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
  hal::Status last_write_ = hal::Status::ok;  // worst of the last tick's writes
};

}  // namespace tandem::app
