#pragma once
// CANopen master for the four wheel drives: hal::WheelBase over any hal::CanBus.
//
// Start-up (start(), blocking, before the loop): NMT reset (node or communication) to all,
// wait for every boot-up, then per drive by SDO: check 0x1000 is a CiA 402 device, write 0x6060
// (mode) and check 0x6061, write 0x1017 (drive heartbeat period), then what the drive does when
// it loses the master, each written and read back: 0x6007 (abort connection option code),
// 0x1029:01 (error behaviour on a communication error) and 0x1016:01 (consumer of the master's
// heartbeat); NMT start, and wait until each drive's heartbeat says operational.
// Every failure is one readable message naming node, object and what was expected; a drive that
// refuses one of the read-back objects or reads back another value than written stops start().
//
// Cycle (read()/write(), non-blocking, no allocation):
//   read():  drains the bus; TPDO1 0x180+n (statusword 0x6041 u16, velocity actual 0x606C i32),
//            TPDO2 0x280+n (position actual 0x6064 i32), heartbeats 0x700+n, EMCY 0x080+n.
//            Returns ok, stale (a TPDO1 older than tpdo_stale_ns) or failed (a drive heartbeat
//            late / not operational / rebooted, or the bus is off). Per-drive detail in
//            DriveStatus.
//   write(): RPDO1 0x200+n (controlword 0x6040 u16 from the CiA 402 helper, target velocity
//            0x60FF i32) for every drive, then SYNC, then the master heartbeat when due.
//            Target velocity is sent as 0 while a drive is not in operation enabled.
//            Non-finite velocities: all targets 0, returns invalid_arg; |v| above
//            max_velocity_radps is clamped and returns invalid_arg.
// A drive that sends a boot-up after start() has lost its configuration: it stays reported as
// heartbeat_ok = false (read() failed) until start() runs again.
// The drives must use the fixed PDO mapping above (the emulator does; for real drives the
// mapping objects 0x1600/0x1A00/0x1A01 must be configured accordingly - not done by start()).
//
// Units: velocity_unit_radps is one unit of 0x60FF/0x606C in rad/s (default 0.001 rad/s, i.e.
// mrad/s; for a drive working in rpm use 2*pi/60 = 0.10472), position_unit_rad one unit of
// 0x6064 (default 0.001 rad). polarity flips a wheel whose motor is mounted mirrored.
//
// Threads: read(), write(), start() and the accessors belong to the loop thread. The emergency
// calls (send_quick_stop_all, send_nmt_stop_all) touch no member state except the immutable
// config and only call bus.send(): they may be called from a watchdog thread if and only if the
// CanBus backend's send() is thread-safe (SocketCAN write() on a raw socket is; SimCanBus is
// not, but the simulation is single-threaded). They are static-style helpers over a bus, so a
// watchdog can also own its own bus handle.
#include <array>
#include <cstdint>
#include <string>

#include "hal/can_bus.hpp"
#include "hal/canopen/cia301.hpp"
#include "hal/canopen/cia402.hpp"
#include "hal/canopen/sdo_client.hpp"
#include "hal/clock.hpp"
#include "hal/wheel_base.hpp"

namespace tandem::canopen {

struct MasterConfig {
  std::array<std::uint8_t, hal::kWheels> node_ids{1, 2, 3, 4};
  std::array<std::int8_t, hal::kWheels> polarity{1, 1, 1, 1};
  OperationMode mode = OperationMode::cyclic_sync_velocity;
  std::int64_t sync_period_ns = 5'000'000;       // the loop period: write() sends one SYNC per call
  std::uint8_t master_node_id = 0x7F;            // heartbeat id the drives consume
  std::uint16_t master_heartbeat_ms = 10;        // master heartbeat producer period
  std::uint16_t drive_heartbeat_ms = 10;         // written to 0x1017 on every drive
  // Written to 0x1016:01 on every drive: how long it waits for the master's heartbeat. The app
  // derives it from master_heartbeat_ms (can.master_loss_reaction.missed_heartbeats); start()
  // refuses less than two producer periods, so that one lost heartbeat does not stop the robot.
  std::uint16_t drive_consumer_timeout_ms = 50;
  // What every drive does when that heartbeat stops: its power stage (0x6007) and its NMT
  // state (0x1029:01). Not the profiles' defaults (fault signal, pre-operational): a drive that
  // stays operational keeps sending its TPDOs, so a master that comes back sees the fault.
  AbortConnection abort_connection = AbortConnection::fault_signal;
  CommErrorBehaviour comm_error = CommErrorBehaviour::no_change;
  std::int64_t drive_heartbeat_timeout_ns = 35'000'000;  // master side: drive heartbeat late
  std::int64_t tpdo_stale_ns = 0;  // TPDO1 older than this is stale; 0 = 2.5 sync periods
  std::int64_t sdo_timeout_ns = 50'000'000;
  int sdo_retries = 2;  // extra attempts after an SDO timeout (start-up only)
  // Frames one read() takes from the bus at most: a flood on our ids (or a bus replaying a
  // backlog) must not make a tick's work unbounded. Four drives send ~12 per period; the rest
  // waits in the socket for the next tick (the age checks see data that falls behind).
  int max_rx_frames_per_read = 64;
  std::int64_t boot_timeout_ns = 2'000'000'000;
  std::int64_t poll_ns = 1'000'000;  // start-up wait granularity
  bool reset_node = true;            // NMT reset node (true) or reset communication (false)
  double velocity_unit_radps = 0.001;
  double position_unit_rad = 0.001;
  double max_velocity_radps = 50.0;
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
  std::uint64_t late_writes = 0;  // write() called more than 2 sync periods after the last
  std::uint64_t rx_budget_hits = 0;  // read()s that stopped at max_rx_frames_per_read
};

class CanopenWheelBase final : public hal::WheelBase, private FrameSink {
 public:
  // Frames on this bus that are not the drives' go here too, on the loop thread, inside read():
  // another node on the same bus (the operator's panel) without a second reader. Set-up only.
  void set_foreign_sink(FrameSink* sink) { foreign_ = sink; }

  CanopenWheelBase(hal::CanBus& bus, hal::Clock& clock, const MasterConfig& config = {});

  // Blocking start-up; false with a message in `error` on failure.
  bool start(std::string& error);
  bool started() const { return started_; }

  hal::Status read(hal::WheelBaseState& out) override;
  hal::Status write(const hal::WheelCommand& cmd) override;

  // Emergency paths (see the thread note above). Quick stop: RPDO cw 0x0002 + velocity 0 to
  // every drive, then SYNC so that synchronous drives apply it at once.
  // Both return how many frames could not be sent.
  static int send_quick_stop_all(hal::CanBus& bus, const MasterConfig& config);
  static int send_nmt_stop_all(hal::CanBus& bus);
  void send_quick_stop_all() const { send_quick_stop_all(bus_, config_); }
  void send_nmt_stop_all() const { send_nmt_stop_all(bus_); }

  const MasterCounters& counters() const { return counters_; }
  const MasterConfig& config() const { return config_; }
  NmtState drive_nmt_state(int wheel) const { return drives_[static_cast<std::size_t>(wheel)].nmt; }
  const PowerStateMachine& power_state_machine(int wheel) const {
    return drives_[static_cast<std::size_t>(wheel)].psm;
  }

 private:
  struct Drive {
    std::uint8_t node = 0;
    PowerStateMachine psm;
    bool booted = false;  // boot-up seen (start-up)
    bool heartbeat_seen = false;
    std::int64_t last_heartbeat_ns = 0;
    NmtState nmt = NmtState::boot_up;
    bool rebooted = false;  // boot-up after start(): configuration lost
    bool tpdo1_seen = false;
    std::int64_t last_tpdo1_ns = 0;
    std::uint16_t statusword = 0;
    std::int32_t velocity_units = 0;
    std::int32_t position_units = 0;
    bool emcy_pending = false;
    std::uint16_t emcy_code = 0;
    std::uint8_t error_register = 0;
  };

  void on_frame(const hal::CanFrame& f) override;  // FrameSink: start-up and read()
  int wheel_of(std::uint8_t node) const;
  void drain();
  bool wait_for(std::int64_t timeout_ns, bool (CanopenWheelBase::*done)() const);
  bool all_booted() const;
  void drain_bounded();  // the loop's: at most max_rx_frames_per_read
  FrameSink* foreign_ = nullptr;
  bool all_operational() const;
  bool configure_drive(int wheel, std::string& error);
  bool write_verified(int wheel, const char* what, std::uint16_t index, std::uint8_t sub,
                      std::uint32_t value, std::uint8_t size, std::string& error);
  void send_counted(const hal::CanFrame& f, int& failures);

  hal::CanBus& bus_;
  hal::Clock& clock_;
  MasterConfig config_;
  SdoClient sdo_;
  std::array<Drive, hal::kWheels> drives_{};
  bool started_ = false;
  std::int64_t next_master_hb_ns_ = 0;
  std::int64_t last_write_ns_ = 0;
  MasterCounters counters_;
};

}  // namespace tandem::canopen
