#pragma once
// Mecanum base kinematics: four wheels with 45-degree rollers in the common arrangement
// (Taheri et al. 2015) in which strafing left turns FL and RR backward and FR and RL forward.
// Base frame: x forward, y left, z up; wz positive counter-clockwise seen from above.
// Wheel sign convention: a positive speed on any wheel pushes the base forward (+x); a drive
// mounted mirrored on the right side flips its sign below this layer.
#include <array>

namespace tandem::model {

enum class Wheel : int { front_left = 0, front_right = 1, rear_left = 2, rear_right = 3 };
inline constexpr int kMecanumWheels = 4;  // same order as hal::WheelBase

struct MecanumGeometry {
  double wheel_radius_m = 0.0762;  // 6-inch wheels
  double half_length_m = 0.25;     // centre to front/rear axle
  double half_width_m = 0.28;      // centre to left/right wheel contact
};

struct BaseTwist {
  double vx_mps = 0.0;
  double vy_mps = 0.0;
  double wz_radps = 0.0;
};

using WheelSpeeds = std::array<double, kMecanumWheels>;  // rad/s, FL FR RL RR

// False when a dimension is not a finite positive number (the config loader names the field).
bool valid(const MecanumGeometry& g);

// Base twist -> wheel angular velocities.
WheelSpeeds mecanum_inverse(const MecanumGeometry& g, const BaseTwist& twist);
// Wheel angular velocities -> base twist (least squares: the four wheels over-determine the
// three twist components; a wheel set that slips is averaged out).
BaseTwist mecanum_forward(const MecanumGeometry& g, const WheelSpeeds& wheel_radps);

}  // namespace tandem::model
