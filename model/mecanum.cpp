#include "model/mecanum.hpp"

#include <cmath>

namespace tandem::model {

bool valid(const MecanumGeometry& g) {
  auto ok = [](double v) { return std::isfinite(v) && v > 0.0; };
  return ok(g.wheel_radius_m) && ok(g.half_length_m) && ok(g.half_width_m);
}

// With 45-degree rollers each wheel can only push along its roller's free direction, which
// gives r*w = vx -+ vy -+ (L + W) wz with the signs below.
WheelSpeeds mecanum_inverse(const MecanumGeometry& g, const BaseTwist& t) {
  const double k = g.half_length_m + g.half_width_m;
  const double inv_r = 1.0 / g.wheel_radius_m;
  return {
      (t.vx_mps - t.vy_mps - k * t.wz_radps) * inv_r,  // front left
      (t.vx_mps + t.vy_mps + k * t.wz_radps) * inv_r,  // front right
      (t.vx_mps + t.vy_mps - k * t.wz_radps) * inv_r,  // rear left
      (t.vx_mps - t.vy_mps + k * t.wz_radps) * inv_r,  // rear right
  };
}

// The pseudo-inverse of the matrix above is (r/4) times its transpose with the wz row divided by
// (L + W), because the columns are orthogonal with squared norm 4.
BaseTwist mecanum_forward(const MecanumGeometry& g, const WheelSpeeds& w) {
  const double k = g.half_length_m + g.half_width_m;
  const double q = 0.25 * g.wheel_radius_m;
  return BaseTwist{
      q * (w[0] + w[1] + w[2] + w[3]),
      q * (-w[0] + w[1] + w[2] - w[3]),
      q * (-w[0] + w[1] - w[2] + w[3]) / k,
  };
}

}  // namespace tandem::model
