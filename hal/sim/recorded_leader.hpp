#pragma once
// A real person as the simulated leader: a recorded table-centre path (x, y, z on a uniform
// grid, e.g. a motion-capture trial resampled by tools/data's preprocessing) played back as the
// leader's intent instead of the dyad-motion plan (hal/sim/dyad_motion.hpp leader_at).
//
// Smoothing: the human in SimWorld pulls toward the intent with a spring AND a damper on the
// intent's velocity, so the velocity must be smooth and must not lag the path (a lag would be
// a phantom pull the recorded person never made). Hence a zero-phase filter: Butterworth-2
// run forward then backward (filtfilt; magnitude squared, no phase), cutoff 4 Hz per pass
// (-6 dB at 4 Hz overall). It keeps voluntary carrying and walking motion (< 3 Hz, the gait's
// step frequency ~2 Hz) and removes tremor (8-12 Hz) and capture noise, which the second
// difference for the acceleration would amplify by 1 / dt^2. Ends are padded by odd
// reflection (2 x0 - x[k]) so the filter has no start/end transient on a moving path.
// Velocity and acceleration: central differences of the smoothed grid.
//
// Start at rest: the recording need not start (or end) at rest, but a run must. The intent
// holds the first position for hold_s, then plays the recording through a time warp tau(t)
// whose rate tau' ramps 0 -> 1 with a minimum-jerk profile over blend_s (and 1 -> 0 over the
// last blend_s, ending on the last position): p = s(tau), v = s'(tau) tau',
// a = s''(tau) tau'^2 + s'(tau) tau''. The person starts from rest and walks into their recorded
// path, never faster than they were recorded; position, velocity and acceleration are
// continuous and zero at both ends. Each ramp adds blend_s / 2 to the run (the run's path lasts
// hold_s + recording + blend_s). A recording already moving at v on its first sample gets a
// start-up acceleration of up to 1.875 v / blend_s (1.9 m/s walking: 1.8 m/s^2 at 2 s).
// First and last positions are those of the smoothed recording (the goal is the last).
// Yaw: a recording has no heading; the intent's yaw stays 0 (SimWorld re-anchors it to the
// settled table's start heading).
//
// Queries interpolate the 200 Hz grid linearly (pose, velocity, acceleration); no allocation,
// deterministic. The path is in the recording's own coordinates; SimWorld shifts it so the
// first sample sits at the settled table.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "hal/sim/dyad_motion.hpp"

namespace tandem::sim {

struct RecordedLeaderConfig {
  double sample_period_s = 0.005;    // spacing of the given positions
  double smoothing_cutoff_hz = 4.0;  // per pass of the forward-backward Butterworth-2
  double hold_s = 0.5;               // rest at the first position before the path starts
  double blend_s = 2.0;              // ramp from rest into the path, and from it to rest
  double min_duration_s = 2.0;       // shorter recordings are refused (>= blend_s)
};

// nullptr when usable, else "field: expected ..." (a string literal).
const char* validate(const RecordedLeaderConfig& config);

class RecordedLeader {
 public:
  using Vec3 = std::array<double, 3>;
  // positions_m[k] is the recording at k * sample_period_s. nullopt with `error` when the
  // config is invalid or the recording is shorter than min_duration_s.
  static std::optional<RecordedLeader> make(const std::vector<Vec3>& positions_m,
                                            const RecordedLeaderConfig& config, std::string& error);

  // Intent at run time t_s (0 = start, at rest at the first position); before 0 and after the
  // end it rests at the first / last position. Allocation-free.
  TablePose at(double t_s) const;
  // Length of the run's path: hold_s + the recording + blend_s.
  double duration_s() const { return plan_.duration_s; }
  // A motionless TrialPlan carrying the path's start (first position, yaw 0) and duration, for
  // code that reads plan().start / plan().duration_s.
  const TrialPlan& plan() const { return plan_; }
  const Vec3& first_m() const { return first_; }
  const Vec3& last_m() const { return last_; }
  const RecordedLeaderConfig& config() const { return config_; }

 private:
  RecordedLeader() = default;

  RecordedLeaderConfig config_{};
  TrialPlan plan_{};
  Vec3 first_{}, last_{};
  // The run's path on the grid, hold included: sample g at g * sample_period_s.
  std::vector<Vec3> pos_, vel_, acc_;
};

}  // namespace tandem::sim
