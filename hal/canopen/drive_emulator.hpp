#pragma once
// A CiA 402 velocity drive for one CANopen node, driven only by CAN frames and time, so the same
// class serves the in-memory simulation (hal/sim/sim_drive_node.hpp) and a stand-alone process
// on a real CAN interface. It depends on hal::CanBus and nothing sim-only.
//
// Behaviour:
// - NMT slave: boot-up message boot_delay_ns after power-on / reset; pre-operational ->
//   operational on NMT start; stopped: no SDO, PDO, EMCY (heartbeat continues). Reset node
//   restores every object, reset communication the 0x1xxx objects.
// - SDO server (expedited) for 0x1000, 0x1001, 0x1016:01, 0x1017, 0x1029:01, 0x6007, 0x6040,
//   0x6041, 0x6060, 0x6061, 0x6064, 0x606C, 0x60FF, with CiA 301 abort codes for unknown
//   objects, wrong sub-index, read-only, length mismatch and invalid values (0x6007 accepts
//   0..3, 0x1029:01 0..2: no manufacturer-specific values).
// - PDOs (operational only): RPDO1 (controlword + target velocity) is latched on receipt and
//   applied at the next SYNC; after each SYNC the drive samples and sends TPDO1 (statusword +
//   velocity actual) and TPDO2 (position actual). Mapping in cia301.hpp.
// - Power state machine per CiA 402 (cia402.hpp next_state), one transition per applied
//   controlword; quick stop and fault reaction decelerate at quick_stop_decel_radps2 and end in
//   switch on disabled / fault when stopped.
// - Velocity loop: first-order lag towards the target (time constant) with an acceleration
//   limit; position integrates velocity. Outside operation enabled the target is zero.
// - Heartbeat producer (0x1017) and consumer (0x1016:01 = node << 16 | time ms): monitoring
//   starts with the first heartbeat from that node. A late heartbeat sends EMCY 0x8130 and
//   reacts as the master configured it, with the profiles' defaults until then:
//   0x6007 abort connection (default 1): 1 fault (the cause clears when heartbeats resume, so a
//   fault reset then succeeds), 2 disable voltage (switch on disabled, coasting), 3 quick stop
//   (quick stop active, then switch on disabled), 0 nothing; 0x1029:01 communication error
//   (default 0): 0 pre-operational (from operational only), 1 no NMT change, 2 stopped. Without
//   a fault, resumed heartbeats clear the error register with an EMCY 0x0000.
// - The same 0x6007 reaction when the connection ends otherwise while operation is enabled: NMT
//   stop or pre-operational (no more PDOs) and reset communication (EMCY 0x8100 with a fault).
// Not thread-safe: one thread calls on_frame / advance_to / the injection hooks.
#include <cstdint>

#include "hal/can_bus.hpp"
#include "hal/canopen/cia301.hpp"
#include "hal/canopen/cia402.hpp"

namespace tandem::canopen {

inline constexpr std::uint32_t kDeviceTypeVelocityDrive = 0x00020192;  // CiA 402, servo drive

struct DriveParams {
  std::uint32_t device_type = kDeviceTypeVelocityDrive;
  double time_constant_s = 0.03;          // velocity loop first-order lag
  double max_accel_radps2 = 40.0;         // acceleration limit of the velocity loop
  double quick_stop_decel_radps2 = 80.0;  // quick stop / fault reaction ramp
  double max_velocity_radps = 60.0;       // target is clamped to +- this
  double velocity_unit_radps = 0.001;     // one unit of 0x60FF / 0x606C
  double position_unit_rad = 0.001;       // one unit of 0x6064
  std::int64_t boot_delay_ns = 2'000'000;
  double stopped_threshold_radps = 0.01;  // "stopped" for the end of quick stop / fault reaction
};

struct DriveEmulatorCounters {
  std::uint64_t frames_in = 0;
  std::uint64_t frames_out = 0;
  std::uint64_t send_failures = 0;
  std::uint64_t sdo_requests = 0;
  std::uint64_t sdo_aborts = 0;
  std::uint64_t syncs = 0;
  std::uint64_t rpdos = 0;
  std::uint64_t malformed = 0;
  std::uint64_t heartbeat_timeouts = 0;
  std::uint64_t emcys = 0;
};

class DriveEmulator {
 public:
  DriveEmulator(std::uint8_t node_id, hal::CanBus& bus, const DriveParams& params = {});

  // Powered on at construction: the boot-up is sent boot_delay_ns after the first advance_to.
  void on_frame(const hal::CanFrame& f, std::int64_t now_ns);
  void advance_to(std::int64_t now_ns);

  // --- fault injection -------------------------------------------------------------------
  // Fault with EMCY `emcy_code`; persistent faults survive a fault reset until cleared.
  void inject_fault(std::uint16_t emcy_code, std::uint8_t error_register = kErrRegGeneric,
                    bool persistent = false);
  void clear_fault_cause();
  // Stops responding: no frames in or out, dynamics coast down; power_cycle() revives it.
  void kill() { killed_ = true; }
  void power_cycle(std::int64_t now_ns);
  void set_heartbeat_enabled(bool on) { heartbeat_enabled_ = on; }
  // XOR applied to the statusword as sent (TPDO and SDO), to emulate a corrupted statusword.
  void set_statusword_corruption(std::uint16_t xor_mask) { sw_xor_ = xor_mask; }

  // --- observation -----------------------------------------------------------------------
  std::uint8_t node_id() const { return node_; }
  double actual_velocity_radps() const { return velocity_radps_; }
  double actual_position_rad() const { return position_rad_; }
  double target_velocity_radps() const { return target_radps_; }
  DriveState state() const { return state_; }
  NmtState nmt_state() const { return nmt_; }
  bool booted() const { return booted_; }
  bool killed() const { return killed_; }
  std::uint16_t statusword() const;
  std::uint16_t controlword() const { return controlword_; }
  std::int8_t mode_of_operation() const { return mode_; }
  std::uint16_t producer_heartbeat_ms() const { return producer_hb_ms_; }
  std::uint32_t consumer_heartbeat() const { return consumer_hb_; }
  AbortConnection abort_connection() const { return abort_connection_; }
  CommErrorBehaviour comm_error_behaviour() const { return comm_error_; }
  std::uint16_t last_emcy_code() const { return last_emcy_; }
  const DriveEmulatorCounters& counters() const { return counters_; }
  const DriveParams& params() const { return params_; }

 private:
  void reset_application();
  void reset_communication(std::int64_t now_ns);
  void send(const hal::CanFrame& f);
  void send_emcy(std::uint16_t code, std::uint8_t reg);
  void handle_nmt(const hal::CanFrame& f, std::int64_t now_ns);
  void handle_sdo(const hal::CanFrame& f);
  void handle_sync();
  void apply_controlword(std::uint16_t cw);
  void enter_fault(std::uint16_t code, std::uint8_t reg);
  void abort_connection_reaction(std::uint16_t emcy_code);
  void on_consumer_timeout();
  void on_consumer_heartbeat();
  void integrate(double dt_s);
  void check_timers(std::int64_t now_ns);
  std::uint32_t sdo_read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                         std::uint8_t& size) const;
  std::uint32_t sdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                          std::uint8_t size);
  std::int32_t velocity_units() const;
  std::int32_t position_units() const;

  std::uint8_t node_;
  hal::CanBus& bus_;
  DriveParams params_;

  // NMT / time
  NmtState nmt_ = NmtState::boot_up;
  bool booted_ = false;
  bool started_ = false;  // advance_to called at least once
  std::int64_t now_ns_ = 0;
  std::int64_t boot_at_ns_ = 0;
  std::int64_t next_hb_ns_ = 0;
  bool killed_ = false;
  bool heartbeat_enabled_ = true;

  // object dictionary
  std::uint16_t producer_hb_ms_ = 0;  // 0x1017
  std::uint32_t consumer_hb_ = 0;     // 0x1016:01
  std::uint16_t controlword_ = 0;     // 0x6040 (last applied)
  std::int8_t mode_ = 0;              // 0x6060 / 0x6061
  std::int32_t target_units_ = 0;     // 0x60FF
  std::uint8_t error_register_ = 0;   // 0x1001
  AbortConnection abort_connection_ = kAbortConnectionDefault;  // 0x6007
  CommErrorBehaviour comm_error_ = kCommErrorDefault;           // 0x1029:01

  // RPDO latched until SYNC
  bool rpdo_pending_ = false;
  VelocityRpdo rpdo_{};

  // heartbeat consumer
  bool consumer_armed_ = false;
  std::int64_t consumer_last_ns_ = 0;
  bool consumer_timed_out_ = false;

  // CiA 402 + dynamics
  DriveState state_ = DriveState::not_ready_to_switch_on;
  bool fault_persistent_ = false;
  std::uint16_t last_emcy_ = 0;
  std::uint16_t sw_xor_ = 0;
  double velocity_radps_ = 0.0;
  double position_rad_ = 0.0;
  double target_radps_ = 0.0;

  DriveEmulatorCounters counters_;
};

}  // namespace tandem::canopen
