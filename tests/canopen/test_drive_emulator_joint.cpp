// The drive emulator's joint personality: its objects, CST (torque on an inertia with viscous
// friction, clamped at 0x6072) and CSP (first-order position lag), by its default joint mapping.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "emulator_rig.hpp"

namespace tandem::canopen {
namespace {

constexpr std::int64_t kMs = 1'000'000;

struct Rig : testing::EmulatorRig {
  explicit Rig(const DriveParams& p) : EmulatorRig(p) {}
  // RPDO1 of the default joint mapping: controlword + target torque; then SYNC and 5 ms.
  std::vector<hal::CanFrame> cycle(std::uint16_t cw, std::int16_t torque) {
    bus.take();
    feed(encode_joint_rpdo1(1, JointMode::torque, {cw, torque, 0}));
    feed(encode_sync());
    for (int i = 0; i < 5; ++i) drive.advance_to(now += kMs);
    return bus.take();
  }
  void enable(std::uint8_t mode) {
    ASSERT_EQ(write(0x6060, 0, mode, 1), 0U);
    feed(encode_nmt(NmtCommand::start, 0));
    cycle(cw::kShutdown, 0);
    cycle(cw::kSwitchOn, 0);
    cycle(cw::kEnableOperation, 0);
    ASSERT_EQ(drive.state(), DriveState::operation_enabled);
  }
};

DriveParams joint() {
  DriveParams p;
  p.kind = DriveKind::joint;
  p.joint_units.rated_torque_nm = 0.8;
  return p;
}

TEST(DriveEmulatorJoint, ObjectsOfTheJointPersonality) {
  Rig r(joint());
  EXPECT_EQ(r.read(0x6076), 800U);  // mNm
  EXPECT_EQ(r.read(0x6072), 1000U);
  EXPECT_EQ(r.write(0x6072, 0, 0, 2), sdo_abort::kInvalidValue);
  EXPECT_EQ(r.write(0x6072, 0, 40000, 2), sdo_abort::kInvalidValue);
  EXPECT_EQ(r.write(0x6072, 0, 500, 2), 0U);
  EXPECT_EQ(r.write(0x6076, 0, 1, 4), sdo_abort::kReadOnly);
  EXPECT_EQ(r.write(0x60FF, 0, 1, 4), sdo_abort::kNoObject);
  EXPECT_EQ(r.write(0x6060, 0, 9, 1), sdo_abort::kInvalidValue);
  EXPECT_EQ(r.write(0x6060, 0, 8, 1), 0U);
  EXPECT_EQ(r.write(0x6060, 0, 10, 1), 0U);
  EXPECT_EQ(r.write(0x607A, 0, 1234, 4), 0U);
  EXPECT_EQ(r.read(0x607A), 1234U);
  // Default mapping: joint_drive.hpp's torque one.
  EXPECT_EQ(r.drive.rpdo_config(0).entries[1], (PdoEntry{0x6071, 0, 16}));
  EXPECT_EQ(r.drive.tpdo_config(0).entries[1], (PdoEntry{0x6064, 0, 32}));
  EXPECT_EQ(r.drive.tpdo_config(1).entries[1], (PdoEntry{0x6077, 0, 16}));
  // And a wheel drive has none of it.
  Rig w(DriveParams{});
  bool ok = true;
  w.bus.take();
  w.feed(encode_sdo_upload_request(1, 0x6071, 0));
  const auto out = w.bus.take();
  ok =
      out.size() == 1 && out[0].data[0] == 0x80 && get_u32(&out[0].data[4]) == sdo_abort::kNoObject;
  EXPECT_TRUE(ok);
  EXPECT_EQ(w.write(0x6060, 0, 10, 1), sdo_abort::kInvalidValue);
}

TEST(DriveEmulatorJoint, TorqueModeIntegratesOnTheInertiaAndClampsAtMaxTorque) {
  Rig r(joint());
  r.enable(10);
  ASSERT_EQ(r.write(0x6072, 0, 500, 2), 0U);
  // 2000 per mille asked, 500 applied: 0.5 x 0.8 Nm x 100 = 40 Nm at the joint; with J = 0.05
  // and b = 0.5 the joint tends to 80 rad/s with a 0.1 s time constant.
  std::vector<hal::CanFrame> out;
  for (int i = 0; i < 40; ++i) out = r.cycle(cw::kEnableOperation, 2000);  // 0.2 s
  const double v_expect = 80.0 * (1.0 - std::exp(-2.0));
  EXPECT_NEAR(r.drive.actual_velocity_radps(), v_expect, 0.02 * v_expect);
  ASSERT_EQ(out.size(), 2U);
  std::uint8_t node = 0;
  JointTpdo2 t2;
  ASSERT_EQ(decode_joint_tpdo2(out[1], node, t2), DecodeError::ok);
  EXPECT_EQ(t2.torque_actual, 500);
  const double rad_per_inc = 2.0 * std::numbers::pi / (4096.0 * 100.0);
  EXPECT_NEAR(t2.velocity_actual * rad_per_inc, r.drive.actual_velocity_radps(), 1.0);
  // Disabled: unpowered, friction only.
  for (int i = 0; i < 40; ++i) r.cycle(cw::kDisableVoltage, 0);
  EXPECT_LT(r.drive.actual_velocity_radps(), 0.2 * v_expect);
  EXPECT_EQ(r.drive.torque_actual_per_mille(), 0);
}

TEST(DriveEmulatorJoint, PositionModeFollowsWithAFirstOrderLag) {
  Rig r(joint());
  r.enable(8);
  const double rad_per_inc = 2.0 * std::numbers::pi / (4096.0 * 100.0);
  const auto target = static_cast<std::int32_t>(std::lround(0.5 / rad_per_inc));
  ASSERT_EQ(r.write(0x607A, 0, static_cast<std::uint32_t>(target), 4), 0U);
  r.cycle(cw::kEnableOperation, 0);  // 5 ms = half a time constant
  EXPECT_NEAR(r.drive.actual_position_rad(), 0.5 * (1.0 - std::exp(-0.5)), 0.01);
  for (int i = 0; i < 20; ++i) r.cycle(cw::kEnableOperation, 0);
  EXPECT_NEAR(r.drive.actual_position_rad(), 0.5, 1e-4);
}

}  // namespace
}  // namespace tandem::canopen
