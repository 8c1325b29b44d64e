#pragma once
#include <array>
#include <cstdint>
#include <optional>

#include "estimator/types.hpp"

namespace tandem::app {

// What only the simulator knows about a tick (ground truth), for InteractionMetrics. World
// frame, planar velocities.
struct InteractionTruth {
  double elapsed_s = 0;      // since the leader path's t = 0
  double human_power_w = 0;  // F_h . v_hold + tau_h * yaw rate (hal/sim/sim_world.hpp)
  double human_force_z_n = 0;  // the human's upward force on the table (their share of the load)
  double intent_vx_mps = 0, intent_vy_mps = 0;  // the leader's intent for the table centre
  // The base's rigid-body velocity at the table centre. The base, not the table: the table
  // also moves with the human's own pull through the grasp compliance, so its velocity would
  // carry part of the leader's motion and hide how late the controller moves the robot. At the
  // table centre, because the intent is that point's: at the base origin every turn would read
  // as a velocity difference (app/metrics.hpp, base_velocity_error_mps).
  double robot_vx_mps = 0, robot_vy_mps = 0;
  double base_vx_mps = 0, base_vy_mps = 0;  // the base origin
  double goal_error_m = 0, goal_yaw_error_rad = 0;
};

// The measures a pHRI study reports per run, fed once per running tick, in fixed-size state
// (the loop does not allocate): the peak interaction force, and from ground truth the human's
// work on the robot, the robot's lag behind the leader's intent, the base's jerk and the time to
// complete the task.
class InteractionMetrics {
 public:
  static constexpr int kMaxLagTicks = 200;  // +-1 s at 200 Hz
  static constexpr double kGoalToleranceM = 0.05;
  static constexpr double kGoalToleranceRad = 0.05;

  InteractionMetrics() = default;
  explicit InteractionMetrics(double period_s) : period_s_(period_s) {}

  void add_force(double force_n);
  // A sample with a non-finite value is dropped and breaks the chain: one NaN would otherwise
  // poison every lag's sums for the rest of the run.
  void add_truth(const InteractionTruth& t);
  // The next sample does not follow the last one by exactly one period (the robot stopped
  // running, the loop skipped periods): no velocity difference and no lag pair spans the gap.
  void break_chain();

  double peak_force_n() const { return peak_force_n_; }
  std::uint64_t truth_samples() const { return truth_samples_; }
  // Each sample stands for one period. nullopt: no ground truth (the real robot).
  std::optional<double> human_work_j() const;
  std::optional<double> human_positive_work_j() const;
  // The mean of the human's upward force: how much of the table's weight the person carries. A
  // robot whose gripper force falls because it carries less shows here as a rise.
  std::optional<double> human_vertical_force_mean_n() const;
  // The lag of the robot's velocity behind the intent (s, > 0: the robot is late) at the peak of
  // their normalized cross-correlation over +-kMaxLagTicks, and that peak's value. Each lag is
  // normalized by the energies of exactly the samples it paired, so a copy delayed by N ticks
  // peaks at N with 1, with no pull toward lag 0 from the shorter overlap of longer lags. The
  // means are not removed: a carry starts and ends at rest, and its mean is the motion itself.
  struct Lag {
    double lag_s = 0;
    double correlation = 0;
  };
  std::optional<Lag> lag() const;
  // RMS over the ticks of |d^3 p / dt^3| of the base origin, from its world-frame velocity by
  // second differences. World frame because the base frame turns: differencing its components
  // would count every change of heading under a steady world velocity as acceleration.
  std::optional<double> base_jerk_rms_mps3() const;
  // From the path's t = 0 (not before it) to the first sample of the last stretch in which the
  // table stayed within the goal tolerances through the last sample; nullopt if it was outside
  // at the end.
  std::optional<double> time_to_complete_s() const;

 private:
  struct Planar {
    double x = 0, y = 0;
  };
  static constexpr int kRing = kMaxLagTicks + 1;  // the current sample and kMaxLagTicks before
  static constexpr int kLags = 2 * kMaxLagTicks + 1;
  static constexpr std::size_t lag_index(int lag) {
    return static_cast<std::size_t>(lag + kMaxLagTicks);
  }
  void add_lag_pairs(Planar intent, Planar robot);
  void add_jerk(Planar base);

  double period_s_ = est::kSamplePeriodS;
  double peak_force_n_ = 0;
  std::uint64_t truth_samples_ = 0;
  double work_j_ = 0, positive_work_j_ = 0, human_force_z_sum_n_ = 0;
  // Mirrored rings (every sample written at i and i + kRing): the last kRing samples are always
  // one contiguous run ending at head_ + kRing, newest last.
  std::array<Planar, 2 * kRing> intent_{}, robot_{};
  int head_ = 0;
  int filled_ = 0;  // samples in the rings since the last break, at most kRing
  std::array<double, kLags> dot_{}, intent_sq_{}, robot_sq_{};  // per lag, over its pairs
  std::array<Planar, 2> base_prev_{};                           // one and two ticks ago
  int base_filled_ = 0;
  double jerk_sq_sum_ = 0;
  std::uint64_t jerk_samples_ = 0;
  bool inside_goal_ = false;
  double inside_since_s_ = 0;
};

}  // namespace tandem::app
