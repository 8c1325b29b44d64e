#pragma once
// CANopen master for the four wheel drives: hal::WheelBase over any hal::CanBus, a thin layer
// over Cia402Master (cia402_master.hpp: start-up, PDO configuration, cycle) with the velocity
// profile: start() configures each drive as described there (mode 0x6060 = `mode`, RPDO1
// controlword 0x6040 + target velocity 0x60FF, TPDO1 statusword 0x6041 + velocity actual
// 0x606C, TPDO2 position actual 0x6064, all configured by SDO and read back).
//
// Cycle (read()/write(), non-blocking, no allocation):
//   read():  drains the bus; returns ok, stale (a TPDO1 older than tpdo_stale_ns) or failed (a
//            drive heartbeat late / not operational / rebooted, or the bus is off). Per-drive
//            detail in DriveStatus.
//   write(): RPDO1 for every drive, then SYNC, then the master heartbeat when due.
//            Target velocity is sent as 0 while a drive is not in operation enabled.
//            Non-finite velocities: all targets 0, returns invalid_arg; |v| above
//            max_velocity_radps is clamped and returns invalid_arg.
// A drive that sends a boot-up after start() has lost its configuration: it stays reported as
// heartbeat_ok = false (read() failed) until start() runs again.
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
#include "hal/canopen/cia402_master.hpp"
#include "hal/canopen/pdo_map.hpp"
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

// The PDOs a velocity (wheel) drive is configured with: RPDO1, TPDO1, TPDO2 of cia301.hpp,
// synchronous (transmission type 1), default COB-IDs of `node`.
using VelocityPdos = ProfilePdos;
inline VelocityPdos velocity_pdos(std::uint8_t node) {
  return profile_pdos(DriveProfile::velocity, node);
}

class CanopenWheelBase final : public hal::WheelBase {
 public:
  // Frames on this bus that are not the drives' go here too, on the loop thread, inside read():
  // another node on the same bus (the operator's panel) without a second reader. Set-up only.
  void set_foreign_sink(FrameSink* sink) { core_.set_foreign_sink(sink); }

  CanopenWheelBase(hal::CanBus& bus, hal::Clock& clock, const MasterConfig& config = {});

  // Blocking start-up; false with a message in `error` on failure.
  bool start(std::string& error);
  bool started() const { return core_.started(); }

  hal::Status read(hal::WheelBaseState& out) override;
  hal::Status write(const hal::WheelCommand& cmd) override;

  // Emergency paths (see the thread note above). Quick stop: RPDO cw 0x0002 + velocity 0 to
  // every drive, then SYNC so that synchronous drives apply it at once.
  // Both return how many frames could not be sent.
  static int send_quick_stop_all(hal::CanBus& bus, const MasterConfig& config);
  static int send_nmt_stop_all(hal::CanBus& bus);
  void send_quick_stop_all() const { send_quick_stop_all(bus_, config_); }
  void send_nmt_stop_all() const { send_nmt_stop_all(bus_); }

  const MasterCounters& counters() const { return core_.counters(); }
  const MasterConfig& config() const { return config_; }
  NmtState drive_nmt_state(int wheel) const { return core_.drive_nmt_state(wheel); }
  const PowerStateMachine& power_state_machine(int wheel) const {
    return core_.power_state_machine(wheel);
  }
  const Cia402Master& master() const { return core_; }

 private:
  hal::CanBus& bus_;
  hal::Clock& clock_;
  MasterConfig config_;
  Cia402Master core_;
};

// The generic master's configuration for these wheels (profile velocity, role "wheel").
BusConfig wheel_bus_config(const MasterConfig& c);

}  // namespace tandem::canopen
