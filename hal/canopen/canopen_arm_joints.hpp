#pragma once
// The arms' joints as CiA 402 drives (issue 12 item 1): hal::ArmJoints over the same master
// as the wheels (Cia402Master, cia402_master.hpp) with a joint profile, 7 joints per arm, on
// one bus per arm or both arms on one bus (14 drives; then arm 1's drives follow arm 0's).
//
// start(): each bus's master start-up (cia402_master.hpp): mode 10 (CST) or 8 (CSP), the
// joint mapping of joint_drive.hpp configured by SDO, 0x6076 rated torque read (it replaces
// JointDriveUnits::rated_torque_nm), 0x6072 max torque written and read back.
// read(arm): drains that arm's bus; 0x6064 / 0x606C / 0x6077 -> rad, rad/s, Nm at the joint
//   (JointDriveUnits, polarity included); stamp = the oldest joint's newest TPDO1 (0 before
//   every joint has sent one); ok / stale / failed as for the wheels (joint_status() per joint).
//   The effort is the torque actual only once it was sampled after the drive's last entry into
//   or exit from operation enabled (torque_measured(); DriveReading::tpdo2_since_power_change):
//   in the cycle a drive enables, its TPDO2 still carries the torque from before (0, braked)
//   while its TPDO1 already says enabled, and a caller taking the gravity off an enabled joint's
//   torque would see the whole gravity load as an interaction. Until then effort_nm is 0 (no
//   measurement, not a measured zero: torque_measured() tells them apart); a TPDO2 that never
//   comes leaves the joint stale after the TPDO1 stale time since the change.
// write(arm): per joint, the power state machine's controlword for request() and, while the
//   drive is in operation enabled and enable is requested,
//     CST: tau = K (q_set - q) - D qdot + g (q, qdot the joint's latest TPDOs, g from
//          set_gravity_nm), sent as 0x6071 per mille saturated at 0x6072 (counted);
//     CSP: 0x607A = q_set;
//   otherwise 0 torque (CST) or the joint's own position (CSP: no jump when it gets enabled).
//   CST sends the law's torque from the first tick enable is requested (the drive applies its
//   latched target on the cycle it enables), so the arm is held from its first enabled cycle.
//   Then SYNC and the master heartbeat on that bus; with a shared bus they go out with arm 1's
//   write, so the loop writes arm 0 then arm 1 each tick. Non-finite inputs: that joint gets 0
//   torque / holds its position, and write() returns invalid_arg.
// No allocation in read()/write(); everything on the loop thread.
#include <array>
#include <cstdint>
#include <string>

#include "hal/arm_joints.hpp"
#include "hal/can_bus.hpp"
#include "hal/canopen/cia402_master.hpp"
#include "hal/canopen/joint_drive.hpp"
#include "hal/clock.hpp"

namespace tandem::canopen {

struct ArmJointsConfig {
  using PerJoint8 = std::array<std::uint8_t, hal::kJointsPerArm>;
  std::array<PerJoint8, hal::kArms> node_ids{PerJoint8{11, 12, 13, 14, 15, 16, 17},
                                             PerJoint8{21, 22, 23, 24, 25, 26, 27}};
  JointMode mode = JointMode::torque;
  std::array<std::array<JointDriveUnits, hal::kJointsPerArm>, hal::kArms> units{};
  std::array<std::array<std::uint16_t, hal::kJointsPerArm>, hal::kArms> max_torque_per_mille{
      {{1000, 1000, 1000, 1000, 1000, 1000, 1000}, {1000, 1000, 1000, 1000, 1000, 1000, 1000}}};
  // Timing, heartbeats, loss reaction, SDO: as for the wheels. drives, node_ids, profile,
  // max_torque_per_mille, config_name and role are filled in per bus.
  BusConfig bus{};
};

struct ArmJointsCounters {
  std::uint64_t torque_saturations = 0;  // commands cut at 0x6072
  std::uint64_t invalid_commands = 0;    // non-finite set-points or torques
};

class CanopenArmJoints final : public hal::ArmJoints {
 public:
  // `right` nullptr (or the same bus as `left`): both arms on `left`.
  CanopenArmJoints(hal::CanBus& left, hal::CanBus* right, hal::Clock& clock,
                   const ArmJointsConfig& config);

  bool start(std::string& error);
  bool started() const;

  hal::Status read(int arm, hal::JointState& out) override;
  hal::Status write(int arm, const hal::JointCommand& cmd) override;

  // What the drives are asked to do (the arming's decision; disable until set).
  void set_request(hal::DriveRequest r) { request_ = r; }
  hal::DriveRequest request() const { return request_; }
  // The gravity torque added in CST, per tick from the model (held until set again).
  void set_gravity_nm(int arm, const hal::JointArray& tau) {
    gravity_nm_[static_cast<std::size_t>(arm)] = tau;
  }
  // As of the last read(arm).
  const hal::DriveStatus& joint_status(int arm, int joint) const {
    return status_[static_cast<std::size_t>(arm)][static_cast<std::size_t>(joint)];
  }
  // As of the last read(arm): its effort_nm[joint] is a torque actual sampled in the drive's
  // present power state (false: the effort is 0, nothing measured since the change yet).
  bool torque_measured(int arm, int joint) const {
    return torque_measured_[static_cast<std::size_t>(arm)][static_cast<std::size_t>(joint)];
  }
  // Units in use (rated torque as read from 0x6076 after start()).
  const JointDriveUnits& units(int arm, int joint) const {
    return units_[static_cast<std::size_t>(arm)][static_cast<std::size_t>(joint)];
  }
  const Cia402Master& master(int arm) const { return masters_[bus_of(arm)]; }
  const ArmJointsCounters& counters() const { return counters_; }
  bool shared_bus() const { return shared_; }

 private:
  std::size_t bus_of(int arm) const { return shared_ ? 0 : static_cast<std::size_t>(arm); }
  int first_drive(int arm) const { return shared_ ? arm * hal::kJointsPerArm : 0; }
  static BusConfig arm_bus_config(const ArmJointsConfig& c, bool shared, int arm);

  bool shared_;
  hal::Clock& clock_;
  ArmJointsConfig config_;
  std::array<Cia402Master, hal::kArms> masters_;
  std::array<std::array<JointDriveUnits, hal::kJointsPerArm>, hal::kArms> units_{};
  std::array<std::array<hal::DriveStatus, hal::kJointsPerArm>, hal::kArms> status_{};
  std::array<std::array<bool, hal::kJointsPerArm>, hal::kArms> torque_measured_{};
  std::array<hal::JointArray, hal::kArms> gravity_nm_{};
  hal::DriveRequest request_ = hal::DriveRequest::disable;
  ArmJointsCounters counters_;
};

}  // namespace tandem::canopen
