#pragma once
// Human dyad carrying a table: a generative model of the table centre's motion, modelled on the
// study's tasks. Used by `tandem-lab synth` (training data) and by the closed-loop simulation's
// human partner (leader_at). Everything is closed form, so pose and its derivatives are exact at
// any time t and the sim may query at any rate; a plan is deterministic for its seed.
//
// Motion = sum of sub-movements (superposition, as in Flash & Hogan / Milner's overlapping
// corrections), each either a minimum-jerk point-to-point move
//   x(tau) = x0 + D (10 tau^3 - 15 tau^4 + 6 tau^5),  tau = (t - t0) / T
// or a cruise: a minimum-jerk speed ramp up, constant speed, ramp down (long walking moves).
// Real carrying is far from one clean bell per move (and a 0.25 s look-ahead is only hard
// because of that), so the plan also holds: overlapping corrective sub-movements at random
// times throughout the trial (a Poisson stream, each partly undoing the accumulated error),
// speed changes and stop-and-go dips on long walks (zero-sum extra cruise profiles inside the
// main plateau), and stalls part-way through moves; blindfolded followers hesitate more.
// On top: gait sway/bounce/surge during walking sub-movements (at step frequency, the surge
// with a second harmonic, scaled by the sub-movement's speed profile) and physiological tremor
// (8-12 Hz). Sizes and durations of corrections and gait are calibrated on real recordings'
// speed, spectrum and constant-velocity error statistics (`tandem-lab stats`, v5).
// The table centre is the mean of the leader's end and the follower's end. The follower
// reproduces the leader's path `lag_s` later but walks with its own gait phase and tremor:
// centre(t) = (L(t) + F(t)) / 2, F(t) = L(t - lag) with phases shifted by follower_phase_rad.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace tandem::sim {

enum class Task : std::uint8_t {
  lateral_left,
  lateral_right,
  forward,
  backward,
  rotate_ccw,
  rotate_cw,
  hallway_left,
  hallway_right,
  lift_forward,   // lift over an obstacle while walking forward
  lift_lateral,   // lift over an obstacle while side-stepping
  open_short,     // open-ended: random combination of 3-4 primitives
  open_long,      // open-ended: random combination of 6-8 primitives
};
inline constexpr int kTaskCount = 12;

enum class Follower : std::uint8_t { sighted, blindfolded };

std::string_view task_name(Task t);
std::string_view follower_name(Follower f);
// False when the name is unknown; `out` is then untouched.
bool parse_task(std::string_view name, Task& out);
// Every task name, comma separated (for "expected one of ..." messages).
std::string task_names();
bool parse_follower(std::string_view name, Follower& out);

// How one dyad moves; drawn once per dyad.
struct DyadStyle {
  double peak_speed_mps = 0.7;      // walking speed of long moves, 0.3-1.2
  double peak_yaw_rate_rps = 0.8;   // rotation speed
  double smoothness = 0.7;          // 0..1: 1 = few, small corrections
  double lag_s = 0.2;               // sighted follower lag, 0.15-0.30
  double gait_freq_hz = 1.8;        // step frequency (vertical bounce); sway at half of it
  double sway_m = 0.015;            // lateral sway amplitude while walking
  double bounce_m = 0.002;          // vertical bounce amplitude while walking
  double surge_m = 0.004;           // fore-aft speed oscillation of steps (along the walk)
  double tremor_m = 0.00004;        // physiological tremor amplitude per axis
  double pause_s = 0.8;             // typical pause between moves
  double hesitation = 0.1;          // probability that a move stalls half-way (sighted)
  double correction_m = 0.12;       // std of a corrective sub-movement's size while walking
  double correction_rate_hz = 1.5;  // mean rate of corrective sub-movements
  double speed_change = 0.25;       // relative size of speed changes on long walks
};

// Component-wise state of the table centre (or of the leader's intent), world frame, z up.
struct TablePose {
  double x_m = 0, y_m = 0, z_m = 0, yaw_rad = 0;
  double vx_mps = 0, vy_mps = 0, vz_mps = 0, yaw_rate_rps = 0;
  double ax_mps2 = 0, ay_mps2 = 0, az_mps2 = 0, yaw_acc_rps2 = 0;
};

// One sub-movement. Dimensions 0..3 are x, y, z [m] and yaw [rad].
struct SubMovement {
  enum class Kind : std::uint8_t { min_jerk, cruise };
  Kind kind = Kind::min_jerk;
  double t0_s = 0;
  double duration_s = 1;   // min_jerk: T; cruise: ramp time Ta
  double cruise_s = 0;     // cruise: constant-speed time Tc (0 for min_jerk)
  std::array<double, 4> delta{};  // total displacement
  // Gait oscillation while this sub-movement walks: lateral unit vector (x, y) and phase.
  bool walking = false;
  double side_x = 0, side_y = 0;
  double phase_rad = 0;
  // The follower's own corrections: they move the follower's end only (lagged like its path).
  bool follower_only = false;
};

struct TrialPlan {
  Task task = Task::forward;
  Follower follower = Follower::sighted;
  DyadStyle style{};
  double lag_s = 0.2;  // effective follower lag for this trial
  double duration_s = 0;
  std::array<double, 4> start{};  // x, y, z, yaw at t = 0
  std::vector<SubMovement> moves;
  std::array<double, 3> tremor_freq_hz{};
  std::array<std::array<double, 3>, 3> tremor_phase_rad{};  // [axis][component]
  double follower_phase_rad = 0;  // follower's gait/tremor phase relative to the leader's
};

// Per-dyad style; deterministic in (seed, dyad).
DyadStyle sample_style(std::uint64_t seed, int dyad);
// A whole trial: rest, the task's moves, rest. Deterministic in (task, style, follower, seed).
TrialPlan plan_trial(Task task, const DyadStyle& style, Follower follower, std::uint64_t seed);
// Table centre as a motion-capture system would see it (before sensor noise). No allocation.
TablePose pose_at(const TrialPlan& plan, double t_s);
// The leader's end alone: what a simulated human leader does when the robot is the follower.
TablePose leader_at(const TrialPlan& plan, double t_s);
// The follower's end: the leader's path lag_s later, with its own gait phase and tremor.
TablePose follower_at(const TrialPlan& plan, double t_s);

// Minimum-jerk profile s(tau) and its derivatives wrt tau, tau clamped to [0, 1].
struct MinJerk {
  static double pos(double tau);
  static double vel(double tau);
  static double acc(double tau);
};

}  // namespace tandem::sim
