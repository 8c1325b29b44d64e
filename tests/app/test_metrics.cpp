#include <gtest/gtest.h>

#include <cmath>

#include "app/metrics.hpp"

using tandem::app::base_velocity_error_mps;
using tandem::model::BaseTwist;

// The base turns in place about the table centre 1.4 m ahead of its origin, exactly as a rigid
// carry of a table the leader spins about its centre: the centre does not move and neither does
// the base's point there, so the error is 0. The origin itself moves at wz * 1.4 m sideways;
// comparing that with the centre's (zero) velocity is what the metric used to do.
TEST(BaseVelocityError, PureRotationAboutTheTableCentreIsZero) {
  const double wz = 0.7;
  const double px = 1.4;
  const BaseTwist about_centre{0.0, -wz * px, wz};
  EXPECT_NEAR(base_velocity_error_mps(about_centre, px, 0.0, 0.0, 0.0), 0.0, 1e-12);
  // The origin-vs-centre comparison reads the full swing of the origin.
  EXPECT_NEAR(base_velocity_error_mps(about_centre, 0.0, 0.0, 0.0, 0.0), wz * px, 1e-12);
  // A point off the axis (centre 0.2 m to the left): still zero when turning about it.
  const double py = 0.2;
  const BaseTwist about_offset{wz * py, -wz * px, wz};
  EXPECT_NEAR(base_velocity_error_mps(about_offset, px, py, 0.0, 0.0), 0.0, 1e-12);
}

// Turning about the centre while the leader also walks: the intended centre velocity is what
// the base's point there must match.
TEST(BaseVelocityError, RotationPlusTranslationComparesAtThePoint) {
  const double wz = -0.5;
  const double px = 1.4;
  const BaseTwist t{0.3, 0.2 - wz * px, wz};
  EXPECT_NEAR(base_velocity_error_mps(t, px, 0.0, 0.3, 0.2), 0.0, 1e-12);
  // 0.1 m/s too slow along x at the point: the error is exactly that.
  EXPECT_NEAR(base_velocity_error_mps(t, px, 0.0, 0.4, 0.2), 0.1, 1e-12);
}

TEST(BaseVelocityError, PureTranslationIsThePlainDifference) {
  const BaseTwist t{0.5, -0.1, 0.0};
  EXPECT_NEAR(base_velocity_error_mps(t, 1.4, 0.3, 0.5, -0.1), 0.0, 1e-12);
  EXPECT_NEAR(base_velocity_error_mps(t, 1.4, 0.3, 0.2, 0.3), 0.5, 1e-12);
}
