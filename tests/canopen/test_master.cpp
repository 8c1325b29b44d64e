// The master's start-up configuration of the drives' reaction to a lost master (0x6007,
// 0x1029:01, 0x1016:01: written and read back on every drive), against four emulated drives on
// a fake bus; a tamper hook on the drives' answers plays a drive that refuses or keeps another
// value.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "emulator_rig.hpp"
#include "hal/canopen/drive_emulator.hpp"
#include "hal/canopen/master.hpp"

namespace tandem::canopen {
namespace {

using testing::FakeBus;
using testing::ManualClock;
using testing::same_pdo;

struct Rig {
  FakeBus master_bus;  // the master's side: its sends land in drive_bus.inbox
  FakeBus drive_bus;   // the drives' side: what they send goes to the master through tamper
  ManualClock clock;
  std::vector<std::unique_ptr<DriveEmulator>> drives;
  // Sees every frame a drive sends to the master; false drops it.
  std::function<bool(hal::CanFrame&)> tamper;

  explicit Rig(const DriveParams& params = {}) {
    master_bus.peer = &drive_bus;
    for (std::uint8_t n = 1; n <= 4; ++n)
      drives.push_back(std::make_unique<DriveEmulator>(n, drive_bus, params));
    clock.on_sleep = [this](std::int64_t now) {
      hal::CanFrame f;
      while (drive_bus.receive(f)) {
        for (auto& d : drives) d->on_frame(f, now);
      }
      for (auto& d : drives) d->advance_to(now);
      for (hal::CanFrame& g : drive_bus.take()) {
        if (!tamper || tamper(g)) master_bus.inbox.push_back(g);
      }
    };
    for (auto& d : drives) d->advance_to(0);
  }
  bool start(const MasterConfig& c, std::string& error) {
    CanopenWheelBase base(master_bus, clock, c);
    return base.start(error);
  }
};

MasterConfig reaction_config() {
  MasterConfig c;
  c.master_heartbeat_ms = 20;
  c.drive_consumer_timeout_ms = 120;
  c.abort_connection = AbortConnection::quick_stop;
  c.comm_error = CommErrorBehaviour::stopped;
  return c;
}

// The SDO requests the master sent to `node`, in order.
std::vector<SdoRequest> requests_to(const std::vector<hal::CanFrame>& sent, std::uint8_t node) {
  std::vector<SdoRequest> out;
  for (const auto& f : sent) {
    SdoRequest r;
    if (classify(f).kind == FrameKind::sdo_request && decode_sdo_request(f, r) == DecodeError::ok &&
        r.node == node)
      out.push_back(r);
  }
  return out;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(MasterStartup, WritesAndReadsBackTheLostMasterReactionOnEveryDrive) {
  Rig r;
  std::string error;
  ASSERT_TRUE(r.start(reaction_config(), error)) << error;
  for (const auto& d : r.drives) {
    EXPECT_EQ(d->abort_connection(), AbortConnection::quick_stop) << int{d->node_id()};
    EXPECT_EQ(d->comm_error_behaviour(), CommErrorBehaviour::stopped);
    EXPECT_EQ(d->consumer_heartbeat(), 0x007F0078U);  // master 0x7F, 120 ms
  }
  for (std::uint8_t n = 1; n <= 4; ++n) {
    const std::vector<SdoRequest> q = requests_to(r.master_bus.sent, n);
    // Each object: its download, then an upload of the same object.
    struct Want {
      std::uint16_t index;
      std::uint8_t sub;
      std::uint32_t value;
      std::uint8_t size;
    };
    for (const Want& w :
         {Want{0x6007, 0, 3, 2}, Want{0x1029, 1, 2, 1}, Want{0x1016, 1, 0x007F0078, 4}}) {
      bool found = false;
      for (std::size_t i = 0; i + 1 < q.size(); ++i) {
        if (q[i].kind != SdoKind::download || q[i].index != w.index || q[i].subindex != w.sub)
          continue;
        found = true;
        EXPECT_EQ(q[i].value, w.value) << std::hex << w.index;
        EXPECT_EQ(q[i].size, w.size) << std::hex << w.index;
        EXPECT_EQ(q[i + 1].kind, SdoKind::upload) << std::hex << w.index;
        EXPECT_EQ(q[i + 1].index, w.index);
        EXPECT_EQ(q[i + 1].subindex, w.sub);
      }
      EXPECT_TRUE(found) << "node " << int{n} << " object " << std::hex << w.index;
    }
  }
}

TEST(MasterStartup, DefaultsAreFaultAndNoNmtChange) {
  Rig r;
  std::string error;
  ASSERT_TRUE(r.start(MasterConfig{}, error)) << error;
  for (const auto& d : r.drives) {
    EXPECT_EQ(d->abort_connection(), AbortConnection::fault_signal);
    EXPECT_EQ(d->comm_error_behaviour(), CommErrorBehaviour::no_change);
    EXPECT_EQ(d->consumer_heartbeat(), 0x007F0032U);
  }
}

TEST(MasterStartup, ADriveThatAbortsTheWriteStopsStartUpNamingNodeObjectAndValue) {
  Rig r;
  r.tamper = [](hal::CanFrame& f) {
    SdoResponse s;
    if (f.id == kCobSdoTx + 3 && decode_sdo_response(f, s) == DecodeError::ok &&
        s.kind == SdoKind::download && s.index == 0x6007) {
      f = encode_sdo_abort(3, 0x6007, 0, sdo_abort::kInvalidValue, true);
    }
    return true;
  };
  std::string error;
  EXPECT_FALSE(r.start(reaction_config(), error));
  EXPECT_TRUE(contains(error, "CANopen node 3 (wheel 2)")) << error;
  EXPECT_TRUE(contains(error, "object 0x6007:0x00")) << error;
  EXPECT_TRUE(contains(error, "= 3 (quick stop)")) << error;
  EXPECT_TRUE(contains(error, "abort code 0x06090030")) << error;
}

TEST(MasterStartup, ADriveThatRefusesAValueItDoesNotImplementStopsStartUp) {
  Rig r;  // no tamper: the emulator itself refuses a manufacturer-specific 0x6007
  MasterConfig c = reaction_config();
  c.abort_connection = static_cast<AbortConnection>(-2);
  std::string error;
  EXPECT_FALSE(r.start(c, error));
  EXPECT_TRUE(contains(error, "CANopen node 1 (wheel 0)")) << error;
  EXPECT_TRUE(contains(error, "object 0x6007:0x00")) << error;
  EXPECT_TRUE(contains(error, "= -2 (manufacturer-specific)")) << error;
  EXPECT_TRUE(contains(error, "abort code 0x06090030")) << error;
}

// The drive acknowledges the write but reads back another value (as a drive does that clamps,
// or whose own parameter set wins): the read-back is what counts.
TEST(MasterStartup, ADriveThatReadsBackAnotherValueStopsStartUpNamingBoth) {
  Rig r;
  r.tamper = [](hal::CanFrame& f) {
    SdoResponse s;
    if (f.id == kCobSdoTx + 2 && decode_sdo_response(f, s) == DecodeError::ok &&
        s.kind == SdoKind::upload && s.index == 0x1029 && s.subindex == 1) {
      f = encode_sdo_upload_response(2, 0x1029, 1, 0, 1);
    }
    return true;
  };
  std::string error;
  EXPECT_FALSE(r.start(reaction_config(), error));
  EXPECT_TRUE(contains(error, "CANopen node 2 (wheel 1)")) << error;
  EXPECT_TRUE(contains(error, "object 0x1029:0x01")) << error;
  EXPECT_TRUE(contains(error, "wrote 2 (stopped), read back 0 (pre-operational)")) << error;
}

TEST(MasterStartup, AConsumerTimeReadBackDifferentStopsStartUp) {
  Rig r;
  r.tamper = [](hal::CanFrame& f) {
    SdoResponse s;
    if (f.id == kCobSdoTx + 4 && decode_sdo_response(f, s) == DecodeError::ok &&
        s.kind == SdoKind::upload && s.index == 0x1016) {
      f = encode_sdo_upload_response(4, 0x1016, 1, 0x007F03E8, 4);
    }
    return true;
  };
  std::string error;
  EXPECT_FALSE(r.start(reaction_config(), error));
  EXPECT_TRUE(contains(error, "CANopen node 4 (wheel 3)")) << error;
  EXPECT_TRUE(contains(error, "object 0x1016:0x01")) << error;
  EXPECT_TRUE(contains(error,
                       "wrote 0x007F0078 (node 127, 120 ms), read back 0x007F03E8 "
                       "(node 127, 1000 ms)"))
      << error;
}

TEST(MasterStartup, AConsumerTimeBelowTwoHeartbeatPeriodsIsRefusedBeforeTheBus) {
  Rig r;
  MasterConfig c = reaction_config();
  c.drive_consumer_timeout_ms = 39;  // master heartbeat every 20 ms
  std::string error;
  EXPECT_FALSE(r.start(c, error));
  EXPECT_TRUE(contains(error, "drive_consumer_timeout_ms = 39")) << error;
  EXPECT_TRUE(contains(error, "at least 2 x master_heartbeat_ms = 40")) << error;
  EXPECT_TRUE(r.master_bus.sent.empty());
}

// Drives with common factory defaults (RPDO1 controlword only, TPDO1 statusword only, TPDO2
// off) can only be driven after the master has configured the mapping it decodes.
TEST(MasterStartup, ConfiguresEveryPdoByTheCia301SequenceThenDrivesFactoryDefaultDrives) {
  DriveParams bare;
  bare.bare_default_mapping = true;
  Rig r(bare);
  CanopenWheelBase base(r.master_bus, r.clock, MasterConfig{});
  std::string error;
  ASSERT_TRUE(base.start(error)) << error;
  for (const auto& d : r.drives) {
    const VelocityPdos want = velocity_pdos(d->node_id());
    EXPECT_TRUE(same_pdo(d->rpdo_config(0), want.rpdo1)) << int{d->node_id()};
    EXPECT_TRUE(same_pdo(d->tpdo_config(0), want.tpdo1)) << int{d->node_id()};
    EXPECT_TRUE(same_pdo(d->tpdo_config(1), want.tpdo2)) << int{d->node_id()};
  }
  // Node 3's RPDO1: each download, in CiA 301's order, followed by the read-back of it.
  std::vector<SdoRequest> q;
  for (const SdoRequest& x : requests_to(r.master_bus.sent, 3))
    if (x.index == 0x1400 || x.index == 0x1600) q.push_back(x);
  struct Step {
    std::uint16_t index;
    std::uint8_t sub;
    std::uint32_t value;
  };
  const Step steps[] = {{0x1400, 1, 0x80000203}, {0x1400, 2, 1},          {0x1600, 0, 0},
                        {0x1600, 1, 0x60400010}, {0x1600, 2, 0x60FF0020}, {0x1600, 0, 2},
                        {0x1400, 1, 0x00000203}};
  ASSERT_EQ(q.size(), 2 * std::size(steps));
  for (std::size_t i = 0; i < std::size(steps); ++i) {
    EXPECT_EQ(q[2 * i].kind, SdoKind::download) << i;
    EXPECT_EQ(q[2 * i].index, steps[i].index) << i;
    EXPECT_EQ(q[2 * i].subindex, steps[i].sub) << i;
    EXPECT_EQ(q[2 * i].value, steps[i].value) << i;
    EXPECT_EQ(q[2 * i + 1].kind, SdoKind::upload) << i;
    EXPECT_EQ(q[2 * i + 1].subindex, steps[i].sub) << i;
  }
  // And then it runs: enabled, at the commanded velocities, positions counting.
  hal::WheelCommand cmd;
  cmd.request = hal::DriveRequest::enable;
  cmd.velocity_radps = {1.0, -1.0, 2.0, 0.5};
  hal::WheelBaseState st;
  hal::Status s = hal::Status::failed;
  for (int i = 0; i < 300; ++i) {
    s = base.read(st);
    base.write(cmd);
    r.clock.sleep_until_ns(r.clock.now + 5'000'000);
  }
  s = base.read(st);
  EXPECT_EQ(s, hal::Status::ok);
  for (int w = 0; w < hal::kWheels; ++w) {
    const auto i = static_cast<std::size_t>(w);
    EXPECT_EQ(st.drive[i].state, hal::DriveState::operation_enabled) << w;
    EXPECT_NEAR(st.velocity_radps[i], cmd.velocity_radps[i], 2e-3) << w;
    EXPECT_NEAR(st.position_rad[i], r.drives[i]->actual_position_rad(), 0.02) << w;
    EXPECT_GT(std::fabs(st.position_rad[i]), 0.5) << w;
  }
  EXPECT_EQ(base.counters().malformed, 0U);
}

TEST(MasterStartup, ADriveThatRefusesAMappingEntryStopsStartUpNamingIt) {
  Rig r;
  r.tamper = [](hal::CanFrame& f) {
    SdoResponse s;
    if (f.id == kCobSdoTx + 2 && decode_sdo_response(f, s) == DecodeError::ok &&
        s.kind == SdoKind::download && s.index == 0x1A00 && s.subindex == 2) {
      f = encode_sdo_abort(2, 0x1A00, 2, sdo_abort::kCannotMap, true);
    }
    return true;
  };
  std::string error;
  EXPECT_FALSE(r.start(MasterConfig{}, error));
  EXPECT_TRUE(contains(error, "CANopen node 2 (wheel 1)")) << error;
  EXPECT_TRUE(contains(error, "TPDO1 mapping entry 2")) << error;
  EXPECT_TRUE(contains(error, "object 0x1A00:0x02")) << error;
  EXPECT_TRUE(contains(error, "= 0x606C0020 (object 0x606C:0x00, 32 bits)")) << error;
  EXPECT_TRUE(contains(error, "abort code 0x06040041")) << error;
}

TEST(MasterStartup, ADriveWhoseMappingReadsBackDifferentStopsStartUp) {
  Rig r;
  r.tamper = [](hal::CanFrame& f) {
    SdoResponse s;
    if (f.id == kCobSdoTx + 4 && decode_sdo_response(f, s) == DecodeError::ok &&
        s.kind == SdoKind::upload && s.index == 0x1600 && s.subindex == 1) {
      f = encode_sdo_upload_response(4, 0x1600, 1, 0x60400008, 4);
    }
    return true;
  };
  std::string error;
  EXPECT_FALSE(r.start(MasterConfig{}, error));
  EXPECT_TRUE(contains(error, "CANopen node 4 (wheel 3)")) << error;
  EXPECT_TRUE(contains(error, "object 0x1600:0x01 (RPDO1 mapping entry 1)")) << error;
  EXPECT_TRUE(contains(error,
                       "wrote 0x60400010 (object 0x6040:0x00, 16 bits), read back 0x60400008 "
                       "(object 0x6040:0x00, 8 bits)"))
      << error;
}

TEST(MasterStartup, ACobIdReadBackDifferentStopsStartUp) {
  Rig r;
  r.tamper = [](hal::CanFrame& f) {
    SdoResponse s;
    if (f.id == kCobSdoTx + 1 && decode_sdo_response(f, s) == DecodeError::ok &&
        s.kind == SdoKind::upload && s.index == 0x1801 && s.subindex == 1 &&
        (s.value & kPdoCobInvalid) == 0) {
      f = encode_sdo_upload_response(1, 0x1801, 1, 0x80000281, 4);  // stays not valid
    }
    return true;
  };
  std::string error;
  EXPECT_FALSE(r.start(MasterConfig{}, error));
  EXPECT_TRUE(contains(error, "CANopen node 1 (wheel 0)")) << error;
  EXPECT_TRUE(contains(error, "object 0x1801:0x01 (TPDO2 COB-ID)")) << error;
  EXPECT_TRUE(contains(error,
                       "wrote 0x00000281 (valid, CAN-id 0x281), read back 0x80000281 "
                       "(not valid)"))
      << error;
}

}  // namespace
}  // namespace tandem::canopen
