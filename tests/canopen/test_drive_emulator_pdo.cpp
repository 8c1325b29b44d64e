// The drive emulator's PDO communication and mapping objects (0x1400/0x1401, 0x1600/0x1601,
// 0x1800/0x1801, 0x1A00/0x1A01): defaults, CiA 301's remapping procedure and its aborts, and
// the cyclic exchange by the configured mapping.
#include <gtest/gtest.h>

#include <vector>

#include "emulator_rig.hpp"

namespace tandem::canopen {
namespace {

constexpr std::int64_t kMs = 1'000'000;

struct Rig : testing::EmulatorRig {
  explicit Rig(const DriveParams& p = {}) : EmulatorRig(p) { bus.take(); }
  // CiA 301's procedure; the first abort code, 0 when every step was acknowledged.
  std::uint32_t remap(std::uint16_t comm, std::uint32_t cob, std::uint8_t type,
                      const std::vector<std::uint32_t>& entries) {
    const auto map = static_cast<std::uint16_t>(comm + 0x200);
    std::uint32_t a = write(comm, 1, cob | kPdoCobInvalid, 4);
    if (a == 0) a = write(comm, 2, type, 1);
    if (a == 0) a = write(map, 0, 0, 1);
    for (std::size_t i = 0; a == 0 && i < entries.size(); ++i)
      a = write(map, static_cast<std::uint8_t>(i + 1), entries[i], 4);
    if (a == 0) a = write(map, 0, static_cast<std::uint32_t>(entries.size()), 1);
    if (a == 0) a = write(comm, 1, cob, 4);
    return a;
  }
  void operational() {
    ASSERT_EQ(write(0x6060, 0, 9, 1), 0U);
    feed(encode_nmt(NmtCommand::start, 0));
  }
  std::vector<hal::CanFrame> sync() {
    bus.take();
    feed(encode_sync());
    now += 5 * kMs;
    drive.advance_to(now);
    return bus.take();
  }
};

TEST(DriveEmulatorPdo, DefaultsAreTheFixedMapping) {
  Rig r;
  EXPECT_EQ(r.read(0x1400, 0), 2U);
  EXPECT_EQ(r.read(0x1400, 1), 0x201U);
  EXPECT_EQ(r.read(0x1400, 2), 1U);
  EXPECT_EQ(r.read(0x1600, 0), 2U);
  EXPECT_EQ(r.read(0x1600, 1), 0x60400010U);
  EXPECT_EQ(r.read(0x1600, 2), 0x60FF0020U);
  EXPECT_EQ(r.read(0x1600, 3), 0U);
  EXPECT_EQ(r.read(0x1401, 1), 0x80000301U);
  EXPECT_EQ(r.read(0x1601, 0), 0U);
  EXPECT_EQ(r.read(0x1800, 1), 0x181U);
  EXPECT_EQ(r.read(0x1800, 2), 1U);
  EXPECT_EQ(r.read(0x1A00, 0), 2U);
  EXPECT_EQ(r.read(0x1A00, 1), 0x60410010U);
  EXPECT_EQ(r.read(0x1A00, 2), 0x606C0020U);
  EXPECT_EQ(r.read(0x1801, 1), 0x281U);
  EXPECT_EQ(r.read(0x1A01, 0), 1U);
  EXPECT_EQ(r.read(0x1A01, 1), 0x60640020U);
}

TEST(DriveEmulatorPdo, MappingChangesOnlyWhileNotValidAndDisabled) {
  Rig r;
  // Valid PDO: neither the count nor an entry may change.
  EXPECT_EQ(r.write(0x1A00, 0, 0, 1), sdo_abort::kDeviceState);
  EXPECT_EQ(r.write(0x1A00, 1, 0x60640020, 4), sdo_abort::kDeviceState);
  EXPECT_EQ(r.write(0x1800, 1, 0x80000181, 4), 0U);
  // Not valid, but the mapping still enabled (:00 = 2): entries are refused.
  EXPECT_EQ(r.write(0x1A00, 1, 0x60640020, 4), sdo_abort::kDeviceState);
  EXPECT_EQ(r.write(0x1A00, 0, 0, 1), 0U);
  EXPECT_EQ(r.write(0x1A00, 1, 0x60640020, 4), 0U);
  EXPECT_EQ(r.read(0x1A00, 1), 0x60640020U);
}

TEST(DriveEmulatorPdo, EntriesThatCannotBeMappedAbort) {
  Rig r;
  ASSERT_EQ(r.write(0x1800, 1, 0x80000181, 4), 0U);
  ASSERT_EQ(r.write(0x1A00, 0, 0, 1), 0U);
  ASSERT_EQ(r.write(0x1400, 1, 0x80000201, 4), 0U);
  ASSERT_EQ(r.write(0x1600, 0, 0, 1), 0U);
  EXPECT_EQ(r.write(0x1A00, 1, 0x20000020, 4), sdo_abort::kCannotMap);  // no such object
  EXPECT_EQ(r.write(0x1A00, 1, 0x10170010, 4), sdo_abort::kCannotMap);  // exists, not mappable
  EXPECT_EQ(r.write(0x1A00, 1, 0x60410020, 4), sdo_abort::kCannotMap);  // 16-bit object as 32
  EXPECT_EQ(r.write(0x1A00, 1, 0x60410110, 4), sdo_abort::kCannotMap);  // no sub-index 1
  EXPECT_EQ(r.write(0x1600, 1, 0x60410010, 4), sdo_abort::kCannotMap);  // a TPDO object
  EXPECT_EQ(r.write(0x1A00, 1, 0x60400010, 4), sdo_abort::kCannotMap);  // an RPDO object
  // :00 = n checks entries 1..n: entry 3 was never written.
  ASSERT_EQ(r.write(0x1A00, 1, 0x60410010, 4), 0U);
  ASSERT_EQ(r.write(0x1A00, 2, 0x60640020, 4), 0U);
  EXPECT_EQ(r.write(0x1A00, 0, 3, 1), sdo_abort::kCannotMap);
  EXPECT_EQ(r.read(0x1A00, 0), 0U);
}

TEST(DriveEmulatorPdo, MoreThan64BitsOrEightEntriesAbort) {
  Rig r;
  ASSERT_EQ(r.write(0x1800, 1, 0x80000181, 4), 0U);
  ASSERT_EQ(r.write(0x1A00, 0, 0, 1), 0U);
  ASSERT_EQ(r.write(0x1A00, 1, 0x60640020, 4), 0U);
  ASSERT_EQ(r.write(0x1A00, 2, 0x606C0020, 4), 0U);
  ASSERT_EQ(r.write(0x1A00, 3, 0x60410010, 4), 0U);
  EXPECT_EQ(r.write(0x1A00, 0, 3, 1), sdo_abort::kPdoLength);  // 80 bits
  EXPECT_EQ(r.write(0x1A00, 0, 9, 1), sdo_abort::kPdoLength);
  EXPECT_EQ(r.write(0x1A00, 0, 2, 1), 0U);  // 64 bits fit
  EXPECT_EQ(r.write(0x1A00, 9, 0, 4), sdo_abort::kNoSubindex);
}

TEST(DriveEmulatorPdo, CommunicationParameterAborts) {
  Rig r;
  EXPECT_EQ(r.write(0x1800, 1, 0x182, 4), sdo_abort::kInvalidValue);       // CAN-id while valid
  EXPECT_EQ(r.write(0x1800, 1, 0x181, 4), 0U);                             // same id: no change
  EXPECT_EQ(r.write(0x1800, 1, 0xA0000181, 4), sdo_abort::kInvalidValue);  // 29-bit id
  EXPECT_EQ(r.write(0x1800, 1, 0x80000000, 4), 0U);
  EXPECT_EQ(r.write(0x1800, 1, 0x00000000, 4), sdo_abort::kInvalidValue);  // valid, CAN-id 0
  EXPECT_EQ(r.write(0x1800, 2, 0, 1), sdo_abort::kInvalidValue);           // acyclic TPDO: not here
  EXPECT_EQ(r.write(0x1800, 2, 255, 1), sdo_abort::kInvalidValue);         // event TPDO: not here
  EXPECT_EQ(r.write(0x1800, 2, 240, 1), 0U);
  EXPECT_EQ(r.write(0x1400, 2, 241, 1), sdo_abort::kInvalidValue);
  EXPECT_EQ(r.write(0x1400, 2, 255, 1), 0U);
  EXPECT_EQ(r.write(0x1400, 0, 2, 1), sdo_abort::kReadOnly);
  EXPECT_EQ(r.write(0x1400, 3, 0, 2), sdo_abort::kNoSubindex);
  EXPECT_EQ(r.write(0x1400, 1, 0x201, 2), sdo_abort::kLengthTooLow);
  EXPECT_EQ(r.write(0x1402, 1, 0x201, 4), sdo_abort::kNoObject);  // RPDO3 does not exist
}

TEST(DriveEmulatorPdo, TpdosAreSentByTheirConfiguredMappingAndRate) {
  Rig r;
  ASSERT_EQ(r.remap(0x1800, 0x181, 2, {0x60640020, 0x60410010}), 0U);
  ASSERT_EQ(r.write(0x1801, 1, 0x80000281, 4), 0U);  // TPDO2 off
  r.operational();
  auto out = r.sync();
  EXPECT_TRUE(out.empty());  // type 2: every second SYNC
  out = r.sync();
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].id, 0x181U);
  ASSERT_EQ(out[0].len, 6);
  EXPECT_EQ(get_u32(&out[0].data[0]), 0U);  // position
  EXPECT_EQ(decode_statusword(get_u16(&out[0].data[4])), DriveState::switch_on_disabled);
  EXPECT_TRUE(r.sync().empty());
  EXPECT_EQ(r.sync().size(), 1U);
}

TEST(DriveEmulatorPdo, RpdoIsAppliedByItsMappingAtSyncOrOnReceipt) {
  Rig r;
  // Target first, controlword second, on another COB-ID; synchronous.
  ASSERT_EQ(r.remap(0x1400, 0x211, 1, {0x60FF0020, 0x60400010}), 0U);
  r.operational();
  auto cycle = [&](std::uint16_t cw, std::int32_t target) {
    std::uint8_t d[6] = {};
    put_u32(&d[0], static_cast<std::uint32_t>(target));
    put_u16(&d[4], cw);
    r.feed(encode_pdo(0x211, d, 6));
  };
  cycle(cw::kShutdown, 0);
  EXPECT_EQ(r.drive.state(), DriveState::switch_on_disabled);  // not before the SYNC
  r.sync();
  EXPECT_EQ(r.drive.state(), DriveState::ready_to_switch_on);
  // The old COB-ID is nobody's now.
  r.feed(encode_rpdo1(1, {cw::kSwitchOn, 0}));
  r.sync();
  EXPECT_EQ(r.drive.state(), DriveState::ready_to_switch_on);
  // Event-driven (255): applied on receipt, no SYNC needed.
  ASSERT_EQ(r.write(0x1400, 2, 255, 1), 0U);
  cycle(cw::kSwitchOn, 0);
  EXPECT_EQ(r.drive.state(), DriveState::switched_on);
  cycle(cw::kEnableOperation, 1500);
  EXPECT_EQ(r.drive.state(), DriveState::operation_enabled);
  r.sync();
  EXPECT_NEAR(r.drive.target_velocity_radps(), 1.5, 1e-9);
  // A frame of another length than the mapping: malformed, ignored.
  const std::uint64_t before = r.drive.counters().malformed;
  std::uint8_t d[4] = {0, 0, 0, 0};
  r.feed(encode_pdo(0x211, d, 4));
  EXPECT_EQ(r.drive.counters().malformed, before + 1);
  EXPECT_EQ(r.drive.state(), DriveState::operation_enabled);
}

TEST(DriveEmulatorPdo, ResetCommunicationAndResetNodeRestoreTheDefaults) {
  for (const NmtCommand reset : {NmtCommand::reset_communication, NmtCommand::reset_node}) {
    Rig r;
    ASSERT_EQ(r.remap(0x1800, 0x191, 3, {0x60640020}), 0U);
    ASSERT_EQ(r.write(0x1400, 1, 0x80000201, 4), 0U);
    r.feed(encode_nmt(reset, 1));
    r.now += 10 * kMs;
    r.drive.advance_to(r.now);
    EXPECT_EQ(r.read(0x1800, 1), 0x181U) << to_string(reset);
    EXPECT_EQ(r.read(0x1800, 2), 1U);
    EXPECT_EQ(r.read(0x1A00, 0), 2U);
    EXPECT_EQ(r.read(0x1A00, 1), 0x60410010U);
    EXPECT_EQ(r.read(0x1400, 1), 0x201U);
  }
}

TEST(DriveEmulatorPdo, BareFactoryDefaults) {
  DriveParams p;
  p.bare_default_mapping = true;
  Rig r(p);
  EXPECT_EQ(r.read(0x1600, 0), 1U);
  EXPECT_EQ(r.read(0x1600, 1), 0x60400010U);
  EXPECT_EQ(r.read(0x1A00, 0), 1U);
  EXPECT_EQ(r.read(0x1A00, 1), 0x60410010U);
  EXPECT_EQ(r.read(0x1801, 1), 0x80000281U);
  r.operational();
  const auto out = r.sync();
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].len, 2);
}

}  // namespace
}  // namespace tandem::canopen
