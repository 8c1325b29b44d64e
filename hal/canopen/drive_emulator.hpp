#pragma once
// A CiA 402 drive for one CANopen node, driven only by CAN frames and time, so the same class
// serves the in-memory simulation (hal/sim/sim_drive_node.hpp) and a stand-alone process on a
// real CAN interface. It depends on hal::CanBus and nothing sim-only. Two personalities
// (DriveParams::kind): a wheel's velocity drive (what follows) and an arm joint's torque /
// position drive (modes 10 / 8, its objects, mapping and model in drive_emulator_joint.cpp;
// status, heartbeat, EMCY and loss reaction as below).
//
// Behaviour:
// - NMT slave: boot-up message boot_delay_ns after power-on / reset; pre-operational ->
//   operational on NMT start; stopped: no SDO, PDO, EMCY (heartbeat continues). Reset node
//   restores every object, reset communication the 0x1xxx objects.
// - SDO server (expedited) for 0x1000, 0x1001, 0x1016:01, 0x1017, 0x1029:01, 0x6007, 0x6040,
//   0x6041, 0x6060, 0x6061, 0x6064, 0x606C, 0x60FF, with CiA 301 abort codes for unknown
//   objects, wrong sub-index, read-only, length mismatch and invalid values (0x6007 accepts
//   0..3, 0x1029:01 0..2: no manufacturer-specific values; 0x6060 3 and 9, a joint 8 and 10).
//   A joint drive has 0x6071, 0x6072, 0x6076, 0x6077, 0x607A instead of 0x60FF.
// - PDO communication and mapping parameters for RPDO1-2 (0x1400/0x1401, 0x1600/0x1601) and
//   TPDO1-2 (0x1800/0x1801, 0x1A00/0x1A01), configurable by SDO as CiA 301 describes (rules and
//   abort codes in drive_emulator_pdo.cpp): :01 COB-ID (bit 31 = not valid; the CAN-id changes
//   only while not valid), :02 transmission type (RPDO 0..240 applied at the next SYNC, 254/255
//   applied on receipt; TPDO 1..240, sent on every n-th SYNC), mapping :00 count and :01..:08
//   entries (index << 16 | sub << 8 | bits; only while the PDO is not valid and :00 = 0; each
//   entry a mappable object of its exact size; 64 bits at most). Defaults after reset node /
//   reset communication: RPDO1 0x200+n type 1 = controlword 0x6040 + target velocity 0x60FF,
//   TPDO1 0x180+n type 1 = statusword 0x6041 + velocity actual 0x606C, TPDO2 0x280+n type 1 =
//   position actual 0x6064 (the fixed mapping of cia301.hpp), RPDO2 0x300+n not valid, empty
//   (DriveParams::bare_default_mapping: factory-style defaults instead).
// - PDOs (operational only) by their configured mapping: synchronous RPDOs are latched on
//   receipt and applied at the next SYNC (other objects first, the controlword last); after each
//   SYNC the drive samples and sends each valid TPDO whose n-th SYNC this is. An RPDO whose
//   length differs from its mapping is counted as malformed and ignored.
// - Power state machine per CiA 402 (cia402.hpp next_state), one transition per applied
//   controlword; quick stop and fault reaction decelerate at quick_stop_decel_radps2 and end in
//   switch on disabled / fault when stopped.
// - Velocity loop: first-order lag towards the target (time constant) with an acceleration
//   limit; position integrates velocity. Outside operation enabled the target is zero.
//   (Joint personality: see drive_emulator_joint.cpp; there an external torque set by a plant,
//   e.g. the arm's gravity from hal/sim/joint_plant.hpp, acts on the joint in CST.)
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
#include <array>
#include <cstdint>

#include "hal/can_bus.hpp"
#include "hal/canopen/cia301.hpp"
#include "hal/canopen/cia402.hpp"
#include "hal/canopen/joint_drive.hpp"
#include "hal/canopen/pdo_map.hpp"

namespace tandem::canopen {

inline constexpr std::uint32_t kDeviceTypeVelocityDrive = 0x00020192;  // CiA 402, servo drive
inline constexpr int kEmulatorPdos = 2;                                // RPDO1-2 and TPDO1-2

// velocity: a wheel drive (modes 3 / 9). joint: an arm joint drive (modes 10 CST / 8 CSP,
// drive_emulator_joint.cpp), with its own objects and default mapping (joint_drive.hpp).
enum class DriveKind : std::uint8_t { velocity, joint };

struct DriveParams {
  DriveKind kind = DriveKind::velocity;
  std::uint32_t device_type = kDeviceTypeVelocityDrive;
  double time_constant_s = 0.03;          // velocity loop first-order lag
  double max_accel_radps2 = 40.0;         // acceleration limit of the velocity loop
  double quick_stop_decel_radps2 = 80.0;  // quick stop / fault reaction ramp
  double max_velocity_radps = 60.0;       // target is clamped to +- this
  double velocity_unit_radps = 0.001;     // one unit of 0x60FF / 0x606C
  double position_unit_rad = 0.001;       // one unit of 0x6064
  std::int64_t boot_delay_ns = 2'000'000;
  double stopped_threshold_radps = 0.01;  // "stopped" for the end of quick stop / fault reaction
  // Default mapping after reset: false = the fixed mapping of cia301.hpp (a master that
  // configures nothing works); true = common factory defaults (RPDO1 controlword only, TPDO1
  // statusword only, TPDO2 not valid), which only a master that configures the PDOs can drive.
  bool bare_default_mapping = false;
  // Joint personality: increments and rated torque (0x6076 = rated_torque_nm * 1000 mNm) as
  // joint_drive.hpp defines them (polarity is the master's: here the drive's own axis), the
  // joint's inertia and viscous friction (CST: torque integrated on them) and the CSP lag.
  JointDriveUnits joint_units{};
  double joint_inertia_kgm2 = 0.05;
  double joint_viscous_nms_per_rad = 0.5;
  double joint_position_time_constant_s = 0.01;
  std::uint16_t joint_max_torque_per_mille = 1000;  // 0x6072 after reset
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
  // The position encoder stops: 0x6064 holds the value it had and 0x606C reads 0 (both come from
  // it), while the drive, its heartbeat and its dynamics go on. false: the encoder reads again.
  void set_encoder_frozen(bool on);
  // XOR applied to the statusword as sent (TPDO and SDO), to emulate a corrupted statusword.
  void set_statusword_corruption(std::uint16_t xor_mask) { sw_xor_ = xor_mask; }

  // --- joint plant coupling (DriveKind::joint; hal/sim/joint_plant.hpp) -----------------
  // External torque at the joint, N m on the drive's own axis (gravity, a push), held until set
  // again; see drive_emulator_joint.cpp for where it acts (CST enabled only).
  void set_joint_external_torque_nm(double tau_nm) { external_torque_nm_ = tau_nm; }
  double joint_external_torque_nm() const { return external_torque_nm_; }
  // Puts the joint at q_rad (drive's own axis, rad at the joint), at rest: the pose an arm starts
  // in. Any time, before or after boot-up; resets keep the position (an absolute encoder).
  void set_joint_position_rad(double q_rad) {
    position_rad_ = q_rad;
    velocity_radps_ = 0.0;
  }

  // --- observation -----------------------------------------------------------------------
  std::uint8_t node_id() const { return node_; }
  double actual_velocity_radps() const { return velocity_radps_; }
  double actual_position_rad() const { return position_rad_; }
  double target_velocity_radps() const { return target_radps_; }
  std::int16_t torque_actual_per_mille() const { return torque_actual_; }       // joint
  std::int16_t target_torque_per_mille() const { return target_torque_; }       // joint
  std::int32_t target_position_increments() const { return target_position_; }  // joint
  std::uint16_t max_torque_per_mille() const { return max_torque_; }            // joint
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
  // Communication + mapping parameters as configured (i = 0 for PDO1, 1 for PDO2).
  const PdoConfig& rpdo_config(int i) const { return rpdo_[static_cast<std::size_t>(i)].config; }
  const PdoConfig& tpdo_config(int i) const { return tpdo_[static_cast<std::size_t>(i)].config; }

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
  // Joint personality (drive_emulator_joint.cpp).
  bool mode_supported(std::int8_t mode) const;
  bool joint_object(std::uint16_t index) const;  // 0x6071/2/6/7, 0x607A; 0x60FF on a joint
  std::uint32_t joint_sdo_read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                               std::uint8_t& size) const;
  std::uint32_t joint_sdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                std::uint8_t size);
  void integrate_joint(double dt_s);
  JointDriveUnits joint_axis() const {
    JointDriveUnits u = params_.joint_units;
    u.polarity = 1;  // the drive's own axis
    return u;
  }
  std::int16_t joint_torque_limit() const;
  // PDO objects and the cyclic exchange (drive_emulator_pdo.cpp).
  void reset_pdos();
  void clear_pending_rpdos();
  bool pdo_object(std::uint16_t index) const;  // 0x1400/1, 0x1600/1, 0x1800/1, 0x1A00/1
  std::uint32_t pdo_sdo_read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                             std::uint8_t& size) const;
  std::uint32_t pdo_sdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                              std::uint8_t size);
  // Bits of a mappable object in that direction, 0 if it does not exist or cannot be mapped.
  std::uint8_t mappable_bits(PdoDirection direction, std::uint16_t index, std::uint8_t sub) const;
  std::uint32_t mapped_value(std::uint16_t index) const;  // TPDO sampling
  bool receive_rpdo(const hal::CanFrame& f);              // false: not one of our RPDOs
  void apply_rpdo_values(int i, std::uint16_t* controlword);
  void send_tpdos();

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
  bool encoder_frozen_ = false;
  std::int32_t frozen_position_units_ = 0;

  // object dictionary
  std::uint16_t producer_hb_ms_ = 0;  // 0x1017
  std::uint32_t consumer_hb_ = 0;     // 0x1016:01
  std::uint16_t controlword_ = 0;     // 0x6040 (last applied)
  std::int8_t mode_ = 0;              // 0x6060 / 0x6061
  std::int32_t target_units_ = 0;     // 0x60FF
  std::int16_t target_torque_ = 0;    // 0x6071 (joint)
  std::int32_t target_position_ = 0;  // 0x607A (joint)
  std::uint16_t max_torque_ = 0;      // 0x6072 (joint)
  std::int16_t torque_actual_ = 0;    // 0x6077 (joint)
  std::uint8_t error_register_ = 0;   // 0x1001
  AbortConnection abort_connection_ = kAbortConnectionDefault;  // 0x6007
  CommErrorBehaviour comm_error_ = kCommErrorDefault;           // 0x1029:01

  // PDOs: configuration, and an RPDO's payload latched until SYNC / a TPDO's SYNC count
  struct PdoSlot {
    PdoConfig config;
    bool pending = false;
    std::uint8_t len = 0;
    std::uint8_t data[8] = {};
    std::uint8_t sync_count = 0;
  };
  std::array<PdoSlot, kEmulatorPdos> rpdo_{};
  std::array<PdoSlot, kEmulatorPdos> tpdo_{};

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
  double external_torque_nm_ = 0.0;  // joint: what the plant applies (drive axis)

  DriveEmulatorCounters counters_;
};

}  // namespace tandem::canopen
