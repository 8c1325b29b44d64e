#pragma once
// Per-tick state estimation: where the robot's handle of the table is and how it moves.
//
// Base odometry (mecanum FK of the drives' measured wheel velocities, integrated to a planar pose)
// plus arm FK of both arms gives the world position of the handle (mid-point of the grippers);
// the causal filter shared with the training-data pipeline turns that position into the
// est::Sample (vx, vy, vz, ax, ay, az) the intent predictor is trained on. The same pass yields
// the gripper displacement from the start pose, which is what the follow controller acts on.
// Allocation-free; update() never throws.
#include <array>
#include <cstdint>

#include "estimator/causal_filter.hpp"
#include "estimator/types.hpp"
#include "hal/arm_joints.hpp"
#include "hal/wheel_base.hpp"
#include "model/mecanum.hpp"

namespace tandem::ctrl {

using Vec3 = std::array<double, 3>;

// One tick's HAL readings as the app collected them. The read statuses travel with the data
// because the safety monitor, not the reader, decides what a stale or failed read means.
struct SensorFrame {
  std::int64_t now_ns = 0;  // HAL clock at the start of the tick
  std::array<hal::Status, hal::kArms> arm_status{hal::Status::failed, hal::Status::failed};
  std::array<hal::JointState, hal::kArms> arm{};
  hal::Status base_status = hal::Status::failed;
  hal::WheelBaseState base{};
};

struct PlanarPose {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
};

struct StateEstimatorConfig {
  model::MecanumGeometry geometry{};
  double gripper_offset_m = 0.025;  // hand -> gripper endpoint (baxter_kinematics.hpp)
  est::CausalFilterConfig filter{};  // the training pipeline's settings (tools/data)
  // Gaps between wheel stamps longer than this are not integrated as one step (odometry is
  // flagged invalid for that tick instead): a long gap means lost data, not slow motion.
  double max_odometry_step_s = 0.05;
  // Late ticks. The filter (and the network after it) runs at a fixed sample period, so a tick
  // that comes k periods after the last one pushes k samples, the handle position interpolated
  // linearly in between, for k up to this many periods: no velocity spike of k times, and the
  // predictor's window stays 5 ms per sample. A longer gap means lost history: the filter starts
  // again (warm-up) and history_reset tells the caller to reset the predictor.
  int max_bridged_gap_periods = 10;
};

inline constexpr int kMaxBridgedGapPeriods =
    64;  // the array below; the config is checked against it

// Returns nullptr when the config is usable, else "field: expected ..." (a string literal).
const char* validate(const StateEstimatorConfig& config);

struct StateEstimate {
  std::uint64_t updates = 0;
  bool arms_valid = false;      // both arm reads ok and finite this tick
  bool odometry_valid = false;  // wheel read ok, finite, and its step integrated this tick
  bool reference_set = false;   // start pose captured (displacements are meaningful)
  bool filter_ready = false;    // the causal filter has seen enough samples
  bool valid = false;           // all four: sample may be pushed into the predictor window

  Vec3 table_position_m{};  // world frame: the handle (mid-point of the two grippers)
  est::Sample sample{};     // world frame velocity [m/s] and acceleration [m/s^2] of the handle
  // The samples this update pushed through the filter, oldest first (the last is `sample`): one
  // per tick, more after a late tick (bridged), none before both sources were seen.
  int new_samples = 0;
  std::array<est::Sample, kMaxBridgedGapPeriods> samples{};
  bool history_reset = false;  // this update restarted the filter after a gap (reset predictors)

  PlanarPose base_pose{};   // world frame, integrated odometry (starts at 0, 0, 0)
  model::BaseTwist base_twist{};  // base frame, mecanum FK of the measured wheel velocities

  std::array<Vec3, hal::kArms> gripper_position_m{};      // base frame
  std::array<Vec3, hal::kArms> gripper_displacement_m{};  // base frame, current - start
  Vec3 mean_displacement_m{};                             // base frame, mean of the two
  // Rotation about base z of the left->right gripper line since the start: the part of the
  // displacement that a yaw of the base (not a translation) restores.
  double yaw_displacement_rad = 0.0;

  // Force each gripper applies to what it holds (base frame), the linear force that explains
  // the measured joint efforts (tau = Jv^T F, least squares): the port variable of the energy
  // tank (energy_tank.hpp) and the interaction-force metric. Zero for an arm whose reading is
  // not finite or whose Jacobian is singular; forces_valid says both arms gave one.
  std::array<Vec3, hal::kArms> gripper_force_n{};
  bool forces_valid = false;

  // The joint pose captured with the reference: what the follow controller holds.
  std::array<hal::JointArray, hal::kArms> reference_q_rad{};
};

class StateEstimator {
 public:
  explicit StateEstimator(const StateEstimatorConfig& config);

  // Back to the power-on state: pose (0, 0, 0), filter empty, reference re-captured on the next
  // tick with valid arm readings.
  void reset();
  // Keep odometry and filter, but take the next valid arm reading as the new start pose.
  void capture_reference();

  const StateEstimate& update(const SensorFrame& frame);
  const StateEstimate& estimate() const { return est_; }
  const StateEstimatorConfig& config() const { return config_; }

 private:
  void integrate_odometry(const SensorFrame& frame);
  void update_arms(const SensorFrame& frame);
  void push_filter(std::int64_t now_ns);

  StateEstimatorConfig config_;
  StateEstimate est_{};
  est::CausalFilter3 filter_;  // handle position -> velocity, acceleration
  bool have_push_ = false;
  std::int64_t last_push_ns_ = 0;
  Vec3 last_pushed_m_{};
  bool have_base_stamp_ = false;
  std::int64_t last_base_stamp_ns_ = 0;
  model::BaseTwist last_twist_{};
  bool have_arms_ = false;
  bool want_reference_ = true;
  std::array<Vec3, hal::kArms> reference_position_m_{};
  double reference_line_yaw_rad_ = 0.0;
};

}  // namespace tandem::ctrl
