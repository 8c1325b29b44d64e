#pragma once
// The one CiA 301/402 master: N drives (1..16) on one hal::CanBus with a per-bus profile, the
// wheels' velocity drives (CanopenWheelBase, master.hpp) and the arm joints' torque/position
// drives (CanopenArmJoints, arm_joints.hpp) alike.
//
// Start-up (start(), blocking, before the loop): NMT reset (node or communication) to all,
// wait for every boot-up, then per drive by SDO: check 0x1000 is a CiA 402 device, write 0x6060
// (mode of the profile) and check 0x6061, write 0x1017 (drive heartbeat period), then what the
// drive does when it loses the master, each written and read back: 0x6007 (abort connection
// option code), 0x1029:01 (error behaviour on a communication error), 0x1016:01 (consumer of
// the master's heartbeat); joints: read 0x6076 (rated torque, mNm, > 0) and write / read back
// 0x6072 (max torque, per mille of 0x6076); then every PDO the profile uses (RPDO1, TPDO1,
// TPDO2) by CiA 301's sequence, each value written and read back: COB-ID with bit 31 (not
// valid), transmission type, mapping :00 = 0, the entries :01..:n, :00 = n, the valid COB-ID;
// NMT start, and wait until each drive's heartbeat says operational.
// Every failure is one readable message naming node, role, object and what was expected; a
// drive that refuses one of the read-back objects or reads back another value stops start().
//
// Profiles and their mapping (synchronous, transmission type 1, default COB-IDs of the node):
//   velocity (CSV 9 / PV 3): cia301.hpp's RPDO1 cw + 0x60FF, TPDO1 sw + 0x606C, TPDO2 0x6064
//   joint torque (CST 10) / joint position (CSP 8): joint_drive.hpp's RPDO1 cw + 0x6071 /
//     cw + 0x607A, TPDO1 sw + 0x6064, TPDO2 0x606C + 0x6077
// The cyclic frames are encoded and decoded by that mapping (pdo_map.hpp): a TPDO whose length
// is not the mapping's is counted as malformed.
//
// Cycle (poll(), send_target(), end_cycle(): non-blocking, no allocation): poll() drains the
// bus (at most max_rx_frames_per_read frames) into per-drive state: TPDO1/TPDO2, heartbeats,
// EMCY; status() judges one drive (failed: heartbeat late / not operational / rebooted /
// bus off; stale: TPDO1 older than tpdo_stale_ns); send_target() sends one drive's RPDO1,
// end_cycle() the SYNC and, when due, the master heartbeat.
// A drive that sends a boot-up after start() has lost its configuration: it stays reported as
// heartbeat_ok = false until start() runs again.
// Threads: everything belongs to the loop thread (see master.hpp for the emergency helpers).
#include <array>
#include <cstdint>
#include <string>

#include "hal/can_bus.hpp"
#include "hal/canopen/cia301.hpp"
#include "hal/canopen/cia402.hpp"
#include "hal/canopen/pdo_map.hpp"
#include "hal/canopen/sdo_client.hpp"
#include "hal/clock.hpp"
#include "hal/wheel_base.hpp"

namespace tandem::canopen {

inline constexpr int kMaxBusDrives = 16;

enum class DriveProfile : std::uint8_t { velocity, joint_torque, joint_position };
const char* to_string(DriveProfile p);

struct BusConfig {
  int drives = 0;  // 1..kMaxBusDrives
  std::array<std::uint8_t, kMaxBusDrives> node_ids{};
  DriveProfile profile = DriveProfile::velocity;
  OperationMode velocity_mode = OperationMode::cyclic_sync_velocity;  // velocity profile only
  // Joint profiles: 0x6072, written and read back per drive (per mille of 0x6076).
  std::array<std::uint16_t, kMaxBusDrives> max_torque_per_mille{};
  // How messages name things: "<config_name>.node_ids[i]" and "CANopen node n (<role> i)".
  const char* config_name = "MasterConfig";
  const char* role = "wheel";
  std::int64_t sync_period_ns = 5'000'000;
  std::uint8_t master_node_id = 0x7F;
  std::uint16_t master_heartbeat_ms = 10;
  std::uint16_t drive_heartbeat_ms = 10;
  std::uint16_t drive_consumer_timeout_ms = 50;
  AbortConnection abort_connection = AbortConnection::fault_signal;
  CommErrorBehaviour comm_error = CommErrorBehaviour::no_change;
  std::int64_t drive_heartbeat_timeout_ns = 35'000'000;
  std::int64_t tpdo_stale_ns = 0;  // 0 = 2.5 sync periods
  std::int64_t sdo_timeout_ns = 50'000'000;
  int sdo_retries = 2;
  int max_rx_frames_per_read = 64;
  std::int64_t boot_timeout_ns = 2'000'000'000;
  std::int64_t poll_ns = 1'000'000;
  bool reset_node = true;
  std::int64_t fault_reset_retry_ns = 100'000'000;
};

struct MasterCounters {
  std::uint64_t rx_frames = 0;
  std::uint64_t tpdo1 = 0;
  std::uint64_t tpdo2 = 0;
  std::uint64_t heartbeats = 0;
  std::uint64_t boot_ups = 0;  // boot-ups seen after start(): a drive rebooted
  std::uint64_t emcys = 0;
  std::uint64_t malformed = 0;  // a known COB-ID with a bad length / content
  std::uint64_t unknown = 0;    // a COB-ID the master does not consume
  std::uint64_t tx_failed = 0;
  std::uint64_t syncs = 0;
  std::uint64_t late_writes = 0;     // write() called more than 2 sync periods after the last
  std::uint64_t rx_budget_hits = 0;  // read()s that stopped at max_rx_frames_per_read
};

// The PDOs a drive of `profile` is configured with (default COB-IDs of `node`).
struct ProfilePdos {
  PdoConfig rpdo1;
  PdoConfig tpdo1;
  PdoConfig tpdo2;
};
ProfilePdos profile_pdos(DriveProfile profile, std::uint8_t node);

// What one drive last reported, in drive units.
struct DriveReading {
  std::uint16_t statusword = 0;
  std::int32_t position = 0;  // 0x6064
  std::int32_t velocity = 0;  // 0x606C
  std::int16_t torque = 0;    // 0x6077 (joint profiles)
  bool tpdo1_seen = false;
  std::int64_t last_tpdo1_ns = 0;
  // Which SYNC cycle the TPDO2 values (0x6077 torque actual) belong to, by arrival order: a
  // drive answers each SYNC with TPDO1 then TPDO2. tpdo1_count counts TPDO1s; power_change_tpdo1
  // is the count at the TPDO1 whose statusword entered or left operation enabled (or the first
  // TPDO1); tpdo2_after is the count when the latest TPDO2 came. A TPDO2 after a later TPDO1
  // than the change's was sampled after the drive's power stage changed: in the changing
  // cycle's TPDO2 a drive still reports the torque from before (0 while braked, the held load
  // when it drops out). A drive sending TPDO2 first only makes this one cycle more cautious.
  std::uint64_t tpdo1_count = 0;
  std::uint64_t power_change_tpdo1 = 0;
  std::int64_t power_change_ns = 0;  // that TPDO1's stamp
  std::uint64_t tpdo2_after = 0;
  bool tpdo2_seen = false;
  bool powered = false;  // statusword of the latest TPDO1 says operation enabled
  bool tpdo2_since_power_change() const { return tpdo2_seen && tpdo2_after > power_change_tpdo1; }
};

class Cia402Master final : private FrameSink {
 public:
  Cia402Master(hal::CanBus& bus, hal::Clock& clock, const BusConfig& config);

  // Frames on this bus that are not the drives' (the operator's panel). Set-up only.
  void set_foreign_sink(FrameSink* sink) { foreign_ = sink; }
  bool start(std::string& error);
  bool started() const { return started_; }

  void poll();  // the loop's drain: at most max_rx_frames_per_read frames
  // One drive's status now (DriveStatus filled; ok / stale / failed as described above).
  hal::Status status(int i, std::int64_t now_ns, hal::DriveStatus& out) const;
  // started, and the bus neither off nor down.
  bool bus_ok() const;
  const DriveReading& reading(int i) const { return drives_[idx(i)].reading; }
  // The controlword for this cycle (the power state machine's step) and whether the target
  // may reach the drive (operation enabled and enable requested).
  std::uint16_t controlword(int i, hal::DriveRequest request, std::int64_t now_ns);
  bool enabled(int i, hal::DriveRequest request) const;
  // RPDO1 of drive i by its mapping: 0x6040 = controlword, 0x60FF / 0x607A = target (i32),
  // 0x6071 = low 16 bits of target. Returns false when the bus refused it.
  bool send_target(int i, std::uint16_t controlword, std::int32_t target);
  // SYNC, then the master heartbeat when due; counts a late cycle. False if a send failed.
  bool end_cycle(std::int64_t now_ns);

  // Joint profiles: 0x6076 as read at start-up (mNm), 0x6072 as written.
  std::uint32_t rated_torque_mnm(int i) const { return drives_[idx(i)].rated_torque_mnm; }
  const BusConfig& config() const { return config_; }
  const MasterCounters& counters() const { return counters_; }
  NmtState drive_nmt_state(int i) const { return drives_[idx(i)].nmt; }
  const PowerStateMachine& power_state_machine(int i) const { return drives_[idx(i)].psm; }
  hal::CanBus& bus() const { return bus_; }

 private:
  struct Drive {
    std::uint8_t node = 0;
    PowerStateMachine psm;
    bool booted = false;
    bool heartbeat_seen = false;
    std::int64_t last_heartbeat_ns = 0;
    NmtState nmt = NmtState::boot_up;
    bool rebooted = false;
    DriveReading reading;
    bool emcy_pending = false;
    std::uint16_t emcy_code = 0;
    std::uint8_t error_register = 0;
    std::uint32_t rated_torque_mnm = 0;
    ProfilePdos pdos;
  };
  static std::size_t idx(int i) { return static_cast<std::size_t>(i); }

  void on_frame(const hal::CanFrame& f) override;
  int drive_of(std::uint8_t node) const;
  void drain();
  bool wait_for(std::int64_t timeout_ns, bool (Cia402Master::*done)() const);
  bool all_booted() const;
  bool all_operational() const;
  bool configure_drive(int i, std::string& error);
  bool configure_pdo(int i, const PdoConfig& p, std::string& error);
  bool write_verified(int i, const char* what, std::uint16_t index, std::uint8_t sub,
                      std::uint32_t value, std::uint8_t size, std::string& error);
  std::string prefix(int i) const;
  void reset_drives();

  hal::CanBus& bus_;
  hal::Clock& clock_;
  BusConfig config_;
  SdoClient sdo_;
  std::array<Drive, kMaxBusDrives> drives_{};
  FrameSink* foreign_ = nullptr;
  bool started_ = false;
  std::int64_t next_master_hb_ns_ = 0;
  std::int64_t last_cycle_ns_ = 0;
  MasterCounters counters_;
};

// True (with "<config_name>.<field> = v: expected ..." in error) when c cannot be used.
bool bus_config_error(const BusConfig& c, std::string& error);

}  // namespace tandem::canopen
