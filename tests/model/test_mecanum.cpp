#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "model/mecanum.hpp"

namespace tandem::model {
namespace {

double uniform(std::mt19937_64& rng, double lo, double hi) {
  const double u = static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
  return lo + (hi - lo) * u;
}

int sign(double v) { return v > 1e-12 ? 1 : (v < -1e-12 ? -1 : 0); }

const MecanumGeometry kGeom{0.1, 0.3, 0.25};

TEST(Mecanum, ForwardOfInverseIsIdentity) {
  std::mt19937_64 rng(5);
  for (int n = 0; n < 100; ++n) {
    const BaseTwist t{uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -2, 2)};
    const BaseTwist back = mecanum_forward(kGeom, mecanum_inverse(kGeom, t));
    EXPECT_NEAR(back.vx_mps, t.vx_mps, 1e-12);
    EXPECT_NEAR(back.vy_mps, t.vy_mps, 1e-12);
    EXPECT_NEAR(back.wz_radps, t.wz_radps, 1e-12);
  }
}

// A consistent wheel set (one that comes from a twist) survives FK then IK unchanged; an
// inconsistent one (only one wheel turning) cannot, since it is not a rigid-body motion.
TEST(Mecanum, InverseOfForwardProjectsOntoRigidMotions) {
  const WheelSpeeds consistent = mecanum_inverse(kGeom, BaseTwist{0.3, -0.2, 0.5});
  const WheelSpeeds back = mecanum_inverse(kGeom, mecanum_forward(kGeom, consistent));
  for (int i = 0; i < kMecanumWheels; ++i) EXPECT_NEAR(back[i], consistent[i], 1e-12);
  const WheelSpeeds lone{1.0, 0.0, 0.0, 0.0};
  const WheelSpeeds proj = mecanum_inverse(kGeom, mecanum_forward(kGeom, lone));
  EXPECT_NEAR(proj[0], 0.75, 1e-12);  // projection onto the 3-D column space
  EXPECT_NEAR(proj[3], 0.25, 1e-12);
}

TEST(Mecanum, PureMotionsHaveKnownSignPatterns) {
  struct Case {
    BaseTwist twist;
    std::array<int, 4> signs;  // FL FR RL RR
  };
  const Case cases[] = {
      {{0.5, 0, 0}, {1, 1, 1, 1}},      // forward: all roll forward
      {{-0.5, 0, 0}, {-1, -1, -1, -1}}, // backward
      {{0, 0.5, 0}, {-1, 1, 1, -1}},    // strafe left
      {{0, -0.5, 0}, {1, -1, -1, 1}},   // strafe right
      {{0, 0, 1.0}, {-1, 1, -1, 1}},    // turn left (CCW): left side back, right side forward
      {{0.5, 0.5, 0}, {0, 1, 1, 0}},    // diagonal front-left: only FR and RL turn
  };
  for (const Case& c : cases) {
    const WheelSpeeds w = mecanum_inverse(kGeom, c.twist);
    for (int i = 0; i < kMecanumWheels; ++i) EXPECT_EQ(sign(w[static_cast<std::size_t>(i)]), c.signs[static_cast<std::size_t>(i)]) << i;
  }
}

TEST(Mecanum, Magnitudes) {
  // Forward at 1 m/s on 0.1 m wheels is 10 rad/s; 1 rad/s yaw moves each contact by (L + W).
  const WheelSpeeds fwd = mecanum_inverse(kGeom, BaseTwist{1.0, 0, 0});
  for (double w : fwd) EXPECT_NEAR(w, 10.0, 1e-12);
  const WheelSpeeds yaw = mecanum_inverse(kGeom, BaseTwist{0, 0, 1.0});
  EXPECT_NEAR(yaw[1], (0.3 + 0.25) / 0.1, 1e-12);
}

TEST(Mecanum, GeometryValidation) {
  EXPECT_TRUE(valid(kGeom));
  EXPECT_FALSE(valid(MecanumGeometry{0.0, 0.3, 0.25}));
  EXPECT_FALSE(valid(MecanumGeometry{0.1, -0.3, 0.25}));
  EXPECT_FALSE(valid(MecanumGeometry{0.1, 0.3, std::nan("")}));
}

}  // namespace
}  // namespace tandem::model
