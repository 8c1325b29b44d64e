#pragma once
// Causal position -> velocity, acceleration filter for the table's (x, y, z), run per sample at
// 200 Hz. The SAME filter makes the training data (tools/data) and runs online in the state
// estimator, so the network is trained on exactly what the robot sees.
//
// Chain per axis:
//   p --[Butterworth 2nd order, fc_p]--> pf --[backward difference]--> v
//   v --[Butterworth 2nd order, fc_a]--> vf --[backward difference]--> a
// Why this shape: motion-capture / odometry noise of ~0.1-0.5 mm becomes ~0.1 m/s after one raw
// difference at 200 Hz and ~50 m/s^2 after two; a low-pass before each difference bounds that,
// and a 2nd-order Butterworth is the shortest-delay filter with a flat pass band that does so.
// The filters are bilinear-transform designs (prewarped), direct form II transposed, in double.
//
// Delay (low-frequency group delay, exact for the digital filters, see *_delay_s()):
//   defaults fc_p = 8 Hz, fc_a = 6 Hz at 200 Hz:  velocity 30.5 ms, acceleration 70.4 ms.
// Noise gain (white position noise sigma -> output std, see *_noise_gain()):
//   defaults: velocity 13.2 /s * sigma (0.3 mm -> 4.0 mm/s), acceleration 248 /s^2 * sigma
//   (0.3 mm -> 0.074 m/s^2). Amplitude response: -3 dB at fc_p for velocity, so walking
//   motion (< 3 Hz) passes and tremor (8-12 Hz) is attenuated.
// Polynomials: a ramp p = v0 t is reproduced as v = v0 exactly after the transient; a parabola
// gives the correct acceleration and the velocity lagging by velocity_delay_s().
// Start-up: the first sample initialises every state as if the table had rested there forever
// (no start transient for a table at rest); ready() turns true after warmup_samples().
#include <array>
#include <cstdint>

#include "estimator/types.hpp"

namespace tandem::est {

struct CausalFilterConfig {
  double sample_period_s = est::kSamplePeriodS;
  double position_cutoff_hz = 8.0;  // fc_p
  double velocity_cutoff_hz = 6.0;  // fc_a
};

// nullptr when usable, else "field: expected ..." (a string literal).
const char* validate(const CausalFilterConfig& config);

// One 2nd-order Butterworth low-pass section with unit DC gain.
class Biquad {
 public:
  Biquad() = default;
  Biquad(double cutoff_hz, double sample_period_s);
  // States as for a constant input x0 held forever.
  void settle(double x0);
  double step(double x) {
    const double y = b0_ * x + z1_;
    z1_ = b1_ * x - a1_ * y + z2_;
    z2_ = b2_ * x - a2_ * y;
    return y;
  }
  // Group delay at DC in samples.
  double dc_delay_samples() const;

 private:
  double b0_ = 1, b1_ = 0, b2_ = 0, a1_ = 0, a2_ = 0;
  double z1_ = 0, z2_ = 0;
};

class CausalFilter3 {
 public:
  using Vec3 = std::array<double, 3>;

  // The config must pass validate(); an invalid one is replaced by the defaults (start-up code
  // calls validate() first and reports the error).
  explicit CausalFilter3(const CausalFilterConfig& config = {});

  void reset();
  // One position sample [m], sample_period_s after the previous one. No allocation.
  void push(const Vec3& position_m);
  bool ready() const { return count_ >= warmup_; }

  const Vec3& velocity_mps() const { return vel_; }
  const Vec3& acceleration_mps2() const { return acc_; }
  // vx, vy, vz, ax, ay, az as the predictor takes them.
  est::Sample sample() const;

  const CausalFilterConfig& config() const { return config_; }
  std::int64_t warmup_samples() const { return warmup_; }
  double velocity_delay_s() const { return vel_delay_s_; }
  double acceleration_delay_s() const { return acc_delay_s_; }
  // Output std per unit std of white position noise: [1/s] and [1/s^2].
  double velocity_noise_gain() const { return vel_gain_; }
  double acceleration_noise_gain() const { return acc_gain_; }

 private:
  CausalFilterConfig config_;
  std::array<Biquad, 3> pos_lp_{}, vel_lp_{};
  Vec3 prev_pf_{}, prev_vf_{}, vel_{}, acc_{};
  std::int64_t count_ = 0;
  std::int64_t warmup_ = 0;
  double vel_delay_s_ = 0, acc_delay_s_ = 0, vel_gain_ = 0, acc_gain_ = 0;
};

}  // namespace tandem::est
