#pragma once
// The safety monitor has the last word on every command sent to the hardware.
//
// States: init -> ready -> running -> safe_stop -> fault.
//   init      sensors not (yet) all fresh / drives not reporting; wheels zero, arms limp-hold.
//   ready     every check passes; waiting for start(). Drives stay disabled.
//   running   controller commands pass (finite-checked, clamped); drives enabled.
//   safe_stop wheels ramp linearly to zero within safe_stop_ramp_s (of measured frame time: late
//             ticks do not stretch it) while the arms hold the pose
//             measured when the stop began; then the drives get quick_stop (fault) or disable
//             (a requested stop, which then stays in safe_stop with stop_complete).
//   fault     a fault is latched; wheels zero, drives quick-stopped/disabled, arms hold.
// A fault of a drive itself (its fault state, EMCY, heartbeat, TPDO age, a drop-out out of
// operation enabled) skips the ramp: one wheel is already braking or coasting, and the other three
// ramping on would turn a mecanum base about it. Every drive gets quick_stop in the same tick
// instead, so all four brake together on their own quick-stop deceleration.
// Faults latch (fixed-size list, no allocation) until reset(). "Availability" problems (stale or
// missing data, heartbeat not yet seen, drives not enabled) only hold init/ready back; once
// running they are faults. Value problems (non-finite, limits, drive fault, EMCY) are faults in
// every state. Not thread-safe: the loop owns it; the watchdog has its own stop path.
#include <array>
#include <cstdint>

#include "control/controller.hpp"
#include "control/state_estimator.hpp"
#include "hal/arm_joints.hpp"
#include "hal/wheel_base.hpp"
#include "model/baxter_kinematics.hpp"

namespace tandem::ctrl {

enum class SafetyState : std::uint8_t { init, ready, running, safe_stop, fault };
const char* to_string(SafetyState state);

// Fault names. Records keep the pointer; compare with has_fault() (string compare).
namespace fault {
inline constexpr const char* kNonFiniteInput = "non_finite_input";
inline constexpr const char* kNonFiniteCommand = "non_finite_command";
inline constexpr const char* kJointPosition = "joint_position_limit";
inline constexpr const char* kJointVelocity = "joint_velocity_limit";
inline constexpr const char* kArmEffort = "arm_effort_limit";
inline constexpr const char* kGripperDisplacement = "gripper_displacement_limit";
inline constexpr const char* kGripSpan = "grip_span_inconsistent";
inline constexpr const char* kBaseSpeed = "base_speed_limit";
inline constexpr const char* kBaseAccel = "base_accel_limit";
inline constexpr const char* kJointStale = "joint_data_stale";
inline constexpr const char* kArmRead = "arm_read_failed";
inline constexpr const char* kBaseStale = "base_data_stale";
inline constexpr const char* kBaseRead = "base_read_failed";
inline constexpr const char* kTpdoStale = "drive_tpdo_stale";
inline constexpr const char* kDriveFault = "drive_fault";
inline constexpr const char* kDriveNotEnabled = "drive_not_enabled";
inline constexpr const char* kDriveDropout = "drive_dropout";  // left operation enabled running
inline constexpr const char* kDriveHeartbeat = "drive_heartbeat_lost";
inline constexpr const char* kDriveEmcy = "drive_emcy";
inline constexpr const char* kEstimate = "estimate_insane";
inline constexpr const char* kPrediction = "prediction_invalid";
inline constexpr const char* kOverrun = "loop_overrun";
inline constexpr const char* kWriteFailed = "hal_write_failed";        // consecutive ticks
inline constexpr const char* kCommandRefused = "hal_command_refused";  // write() said invalid_arg
}  // namespace fault

inline constexpr int kMaxAccelWindowTicks = 63;

struct SafetyConfig {
  double period_s = 0.005;

  // Joints (both arms). Measured positions must stay inside [lower + margin, upper - margin];
  // commanded positions are clamped into the same band.
  hal::JointArray joint_lower_rad = model::baxter_joint_limits().lower_rad;
  hal::JointArray joint_upper_rad = model::baxter_joint_limits().upper_rad;
  double joint_position_margin_rad = 0.02;
  hal::JointArray joint_max_velocity_radps = model::baxter_joint_limits().velocity_radps;
  // Interaction-force proxy: |measured effort| per joint (the impedance torque).
  hal::JointArray max_effort_nm{25.0, 25.0, 25.0, 25.0, 8.0, 8.0, 8.0};
  // |per-arm displacement from the arms' hold| (the start pose, raised by the controller's lift
  // while running); follow mode stands at v / gain_xy_per_s.
  double max_gripper_displacement_m = 0.25;
  // Both grippers hold one rigid table, so the distance between them (each arm's FK from its own
  // joint readings) may change only by the grasps' give. A frozen or slipped joint encoder on
  // either arm breaks that as soon as the table moves, though every reading stays fresh and
  // inside its limits: the one check that sees a stale position behind a live drive. The
  // simulation's grasp springs give at most 0.4 mm over every task; a real grasp's give has to
  // be measured on the robot and the limit set above it. 0 = no check: a bench whose two arms
  // hold no table (config/vcan.yaml's simulated arms, each pushed on its own).
  double max_grip_span_change_m = 0.01;
  double max_stiffness_nm_per_rad = 500.0;  // command clamp
  double max_damping_nms_per_rad = 50.0;    // command clamp

  // Base: measured (odometry) limits and the command clamp.
  double max_base_speed_mps = 1.2;
  double max_base_yaw_rate_radps = 1.5;
  double max_base_accel_mps2 = 3.0;
  int accel_window_ticks = 10;  // finite difference span of the acceleration check
  double max_wheel_speed_radps = 15.0;
  // Commanded wheel acceleration limit (rate of the set-points), rad/s^2; 0 = none. Above what
  // the controller's acceleration limits produce (~42 rad/s^2 for its defaults), so it only
  // acts on a command that jumps.
  double max_wheel_accel_radps2 = 60.0;

  // Staleness: now - stamp.
  std::int64_t max_joint_age_ns = 20'000'000;
  std::int64_t max_base_age_ns = 20'000'000;
  std::int64_t max_tpdo_age_ns = 20'000'000;
  // Running with a drive not in operation_enabled for longer than this is a fault.
  int drive_enable_grace_ticks = 100;

  // Estimator output sanity (state estimate sample, world frame).
  double max_table_speed_mps = 2.5;
  double max_table_accel_mps2 = 30.0;
  // Consecutive ticks with an invalid (non-finite) prediction before it is a fault; 0 = never
  // (the controller falls back to follow on its own).
  int max_prediction_invalid_ticks = 0;
  // Consecutive overrunning ticks before it is a fault; 0 = never.
  int max_consecutive_overruns = 1;
  // Consecutive ticks whose HAL write failed (a frame not sent: the drives keep an old
  // set-point while SYNC may still reach them) before it is a fault; 0 = never. A write the
  // backend refused as invalid (a non-finite or out-of-range command got past the filter) is a
  // fault at once.
  int max_consecutive_write_failures = 2;

  double safe_stop_ramp_s = 0.5;
  hal::JointArray hold_stiffness_nm_per_rad{30.0, 30.0, 20.0, 20.0, 8.0, 8.0, 4.0};
  hal::JointArray hold_damping_nms_per_rad{3.0, 3.0, 2.0, 2.0, 0.8, 0.8, 0.4};
};

// Returns nullptr when the config is usable, else "field: expected ..." (a string literal).
const char* validate(const SafetyConfig& config);

// Per-tick facts the monitor cannot see in the sensor frame.
struct SafetyTick {
  std::uint64_t tick = 0;
  bool overrun = false;       // the runner skipped at least one period before this tick
  bool prediction_ok = true;  // prediction_finite(...) or "no prediction used"
  // The previous tick's HAL writes (they happen after the monitor's step).
  bool write_failed = false;   // some write returned failed
  bool write_refused = false;  // some write returned invalid_arg
};

struct FaultRecord {
  const char* name = nullptr;  // one of fault::k*
  std::uint64_t tick = 0;      // SafetyTick::tick when raised
  int index = -1;      // arm * 7 + joint, arm (displacement), kWheelIndexBase + wheel, or -1
  double value = 0.0;  // the offending value (NaN for non-finite)
};

inline constexpr int kMaxFaults = 32;
inline constexpr int kWheelIndexBase = 100;  // FaultRecord::index of wheel/drive w

struct SafetyOutput {
  SafetyState state = SafetyState::init;
  std::array<hal::JointCommand, hal::kArms> arm{};
  hal::WheelCommand wheels{};     // velocities zero + request disable until running
  bool commands_clamped = false;  // this tick
  bool stop_complete = false;     // ramp done, quick_stop/disable requested
  int new_faults = 0;             // latched this tick
};

class SafetyMonitor {
 public:
  explicit SafetyMonitor(const SafetyConfig& config);

  // The checks and the filter. `command` is the controller's output for this tick.
  const SafetyOutput& step(const SensorFrame& frame, const StateEstimate& estimate,
                           const ControlOutput& command, const SafetyTick& tick);

  bool start();         // ready -> running; false in any other state
  void request_stop();  // running/ready -> safe_stop without a fault (SIGINT, end of run)
  // Latch a fault found outside the monitor (e.g. the runner saw the watchdog trip).
  void raise(const char* name, std::uint64_t tick, int index = -1, double value = 0.0);
  // Clears latched faults and goes back to init; allowed from fault and a completed stop.
  // The next tick requests fault_reset from drives that report a fault.
  bool reset();

  SafetyState state() const { return state_; }
  const SafetyOutput& output() const { return out_; }
  int fault_count() const { return fault_count_; }
  const FaultRecord& fault_at(int i) const { return faults_[static_cast<std::size_t>(i)]; }
  bool has_fault(const char* name) const;
  // The largest grip span change seen since construction (check_arms), for the run summary.
  double max_grip_span_change_seen_m() const { return max_grip_span_change_seen_m_; }
  std::uint64_t faults_dropped() const { return faults_dropped_; }  // list was full
  const SafetyConfig& config() const { return config_; }

 private:
  static constexpr int kSpeedRing = kMaxAccelWindowTicks + 1;
  void availability(const char* name, std::uint64_t tick, int index, double value, bool& available);
  void check_arms(const SensorFrame& frame, const StateEstimate& estimate, double hold_lift_m,
                  const SafetyTick& tick, bool& available);
  void check_base(const SensorFrame& frame, const StateEstimate& estimate, const SafetyTick& tick,
                  bool& available);
  void check_drives(const SensorFrame& frame, const SafetyTick& tick, bool& available);
  bool check_drive_status(const hal::DriveStatus& d, int index, const SafetyTick& tick,
                          bool& available);
  void check_joint_drives(const hal::JointState& js, int arm, const SafetyTick& tick,
                          bool& available);
  void check_estimate(const StateEstimate& estimate, const SafetyTick& tick);
  bool filter_command(const ControlOutput& command, const SafetyTick& tick);
  void hold_arms(const std::array<hal::JointArray, hal::kArms>& q);
  void enter_stop(bool for_fault);
  void enter_fault(hal::DriveRequest request, bool capture_hold);
  void latch(const char* name, std::uint64_t tick, int index, double value);

  SafetyConfig config_;
  SafetyState state_ = SafetyState::init;
  SafetyOutput out_{};
  std::array<FaultRecord, kMaxFaults> faults_{};
  int fault_count_ = 0;
  std::uint64_t faults_dropped_ = 0;
  int new_faults_ = 0;

  std::array<hal::JointArray, hal::kArms> last_good_q_{};
  std::array<bool, hal::kArms> have_good_q_{};
  std::array<hal::JointArray, hal::kArms> hold_q_{};
  double max_grip_span_change_seen_m_ = 0.0;

  std::array<double, kSpeedRing> speed_x_ring_{};
  std::array<double, kSpeedRing> speed_y_ring_{};
  std::array<std::int64_t, kSpeedRing> time_ring_{};
  int ring_count_ = 0;
  int ring_head_ = 0;

  bool drives_enabled_ = false;
  bool drive_fault_seen_ = false;
  bool drive_level_fault_ = false;  // a drive's own fault latched (see the header comment)
  std::array<bool, hal::kWheels> enabled_since_start_{};
  int not_enabled_ticks_ = 0;
  int overrun_run_ = 0;
  int write_fail_run_ = 0;
  int prediction_bad_run_ = 0;

  std::array<double, hal::kWheels> ramp_from_radps_{};
  std::int64_t ramp_ns_;
  std::int64_t period_ns_;
  std::int64_t now_ns_ = 0;  // this step's frame time
  std::int64_t stop_start_ns_ = 0;
  bool ramp_zero_sent_ = false;  // the ramp's last (zero) command went out
  std::int64_t last_sent_ns_ = 0;  // frame time of the previous step's output
  bool stop_for_fault_ = false;
  bool stop_requested_ = false;
  hal::DriveRequest fault_request_ = hal::DriveRequest::disable;
};

}  // namespace tandem::ctrl
