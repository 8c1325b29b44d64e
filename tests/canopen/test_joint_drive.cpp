#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "hal/canopen/joint_drive.hpp"

namespace tandem::canopen {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(JointDrive, UnitsFollowEncoderAndGear) {
  JointDriveUnits u;
  u.increments_per_rev = 4096;
  u.gear_ratio = 100;
  u.rated_torque_nm = 0.5;
  // One joint revolution is 409600 increments.
  EXPECT_DOUBLE_EQ(position_rad(u, 409600), 2 * kPi);
  EXPECT_DOUBLE_EQ(position_rad(u, -102400), -kPi / 2);
  EXPECT_DOUBLE_EQ(velocity_radps(u, 204800), kPi);
  // 100 per mille of 0.5 Nm at the motor is 5 Nm at the joint.
  EXPECT_DOUBLE_EQ(torque_nm(u, 100), 5.0);
  EXPECT_EQ(torque_per_mille(u, 5.0, 3000), 100);
  EXPECT_EQ(position_increments(u, kPi / 2), 102400);
  // Round trips within half a unit.
  for (double q : {-2.9, -0.3, 0.0, 1.234567, 3.0}) {
    EXPECT_NEAR(position_rad(u, position_increments(u, q)), q, 0.5 * 2 * kPi / 409600);
  }
}

TEST(JointDrive, PolarityFlipsEveryDirection) {
  JointDriveUnits u;
  u.polarity = -1;
  EXPECT_LT(position_rad(u, 1000), 0.0);
  EXPECT_LT(velocity_radps(u, 1000), 0.0);
  EXPECT_LT(torque_nm(u, 10), 0.0);
  EXPECT_LT(torque_per_mille(u, 1.0, 1000), 0);
  EXPECT_LT(position_increments(u, 0.5), 0);
  EXPECT_NEAR(position_rad(u, position_increments(u, 0.5)), 0.5, 1e-4);
}

TEST(JointDrive, TorqueCommandsSaturateAtTheDrivesLimit) {
  JointDriveUnits u;  // 0.5 Nm rated x 100: 50 Nm per 1000 per mille
  bool cut = false;
  EXPECT_EQ(torque_per_mille(u, 40.0, 1500, &cut), 800);
  EXPECT_FALSE(cut);
  EXPECT_EQ(torque_per_mille(u, 100.0, 1500, &cut), 1500);
  EXPECT_TRUE(cut);
  EXPECT_EQ(torque_per_mille(u, -100.0, 1500, &cut), -1500);
  EXPECT_TRUE(cut);
  EXPECT_EQ(torque_per_mille(u, std::numeric_limits<double>::quiet_NaN(), 1500, &cut), 0);
  EXPECT_EQ(torque_per_mille(u, 1e12, 32767), 32767);
  EXPECT_EQ(position_increments(u, 1e12), std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(position_increments(u, std::numeric_limits<double>::quiet_NaN()), 0);
}

TEST(JointDrive, ValidateNamesTheField) {
  JointDriveUnits u;
  EXPECT_EQ(validate(u), nullptr);
  u.gear_ratio = 0;
  EXPECT_STREQ(validate(u), "gear_ratio: expected a finite number > 0");
  u = {};
  u.increments_per_rev = std::numeric_limits<double>::infinity();
  EXPECT_STREQ(validate(u), "increments_per_rev: expected a finite number > 0");
  u = {};
  u.rated_torque_nm = -1;
  EXPECT_STREQ(validate(u), "rated_torque_nm: expected a finite number > 0");
  u = {};
  u.polarity = 0;
  EXPECT_STREQ(validate(u), "polarity: expected 1 or -1");
}

TEST(JointDrive, PdosRoundTripInBothModes) {
  JointRpdo r;
  r.controlword = 0x000F;
  r.target_torque = -1234;
  hal::CanFrame f = encode_joint_rpdo1(5, JointMode::torque, r);
  EXPECT_EQ(f.id, 0x205u);
  EXPECT_EQ(f.len, 4);
  std::uint8_t node = 0;
  JointRpdo back;
  ASSERT_EQ(decode_joint_rpdo1(f, JointMode::torque, node, back), DecodeError::ok);
  EXPECT_EQ(node, 5);
  EXPECT_EQ(back.controlword, 0x000F);
  EXPECT_EQ(back.target_torque, -1234);
  // A torque-mode frame is not a position-mode one: the length tells them apart.
  EXPECT_EQ(decode_joint_rpdo1(f, JointMode::position, node, back), DecodeError::wrong_length);

  r.target_position = -7654321;
  f = encode_joint_rpdo1(9, JointMode::position, r);
  EXPECT_EQ(f.len, 6);
  ASSERT_EQ(decode_joint_rpdo1(f, JointMode::position, node, back), DecodeError::ok);
  EXPECT_EQ(back.target_position, -7654321);
  EXPECT_EQ(back.target_torque, 0);

  f = encode_joint_tpdo1(7, {0x1237, -409600});
  EXPECT_EQ(f.id, 0x187u);
  JointTpdo1 t1;
  ASSERT_EQ(decode_joint_tpdo1(f, node, t1), DecodeError::ok);
  EXPECT_EQ(t1.statusword, 0x1237);
  EXPECT_EQ(t1.position_actual, -409600);

  f = encode_joint_tpdo2(7, {-20480, -321});
  EXPECT_EQ(f.id, 0x287u);
  JointTpdo2 t2;
  ASSERT_EQ(decode_joint_tpdo2(f, node, t2), DecodeError::ok);
  EXPECT_EQ(t2.velocity_actual, -20480);
  EXPECT_EQ(t2.torque_actual, -321);
  // Little-endian on the wire: the low byte of the velocity first.
  EXPECT_EQ(f.data[0], 0x00);
  EXPECT_EQ(f.data[1], 0xB0);

  f.len = 5;
  EXPECT_EQ(decode_joint_tpdo2(f, node, t2), DecodeError::wrong_length);
  f = encode_joint_tpdo1(7, {});
  EXPECT_EQ(decode_joint_tpdo2(f, node, t2), DecodeError::wrong_cob_id);
}

}  // namespace
}  // namespace tandem::canopen
