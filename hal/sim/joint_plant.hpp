#pragma once
// The physics of an arm whose joints are emulated CiA 402 drives (issue 12 item 1): couples the 7
// joint DriveEmulators (hal/canopen/drive_emulator.hpp, DriveKind::joint) of one arm to the arm.
//
// Each emulator integrates its own joint (inertia, viscous friction, the motor torque the
// firmware commands). It knows no gravity. JointPlant::step() reads the 7 joint angles (each
// emulator's own angle in rad at the joint, not its quantised encoder count) and computes
//   tau_ext = -gravity_torque_nm(arm, q) + J(q)^T F
// (gravity pulling the arm down, model/baxter_dynamics.hpp; F an optional push in N at the
// gripper, URDF base frame, J the gripper's linear Jacobian) and sets it on every emulator as its
// external torque until the next step. Why: on the real arm the drives only make the torque they
// are told; what holds the arm up is the firmware's gravity compensation (the g of
// CanopenArmJoints::set_gravity_nm). An emulated arm without gravity would hold its pose with
// any g, so a missing or wrong compensation would go unnoticed; with this plant an arm whose
// drives get no g sags until its impedance spring carries the load.
// Simplifications: the joints' inertias are independent (diagonal, no coupling between joints,
// no Coriolis terms) and the coupling is a zero-order hold at the plant's step (1 ms in
// JointDriveSim); gravity acts only while a drive is enabled in CST (drive_emulator_joint.cpp:
// a joint that is not driven is braked), so an arm starts where it was put.
//
// Angles: an emulator counts on its own axis (polarity +1 on the drive side); the URDF angle is
// polarity * drive angle, as JointDriveUnits::polarity of the firmware's configuration says, and
// a URDF torque enters the drive as polarity * torque.
//
// JointDriveSim: the wiring of tandem-drive-sim's joint nodes (and of the tests): the joint
// emulators of one or two arms on one or two buses, a JointPlant per arm, stepped by time.
// Everything is allocated at construction; on_frame / advance_to / step do not allocate.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hal/arm_joints.hpp"
#include "hal/can_bus.hpp"
#include "hal/canopen/drive_emulator.hpp"
#include "hal/sim/arm_plant.hpp"
#include "hal/sim/sim_clock.hpp"
#include "model/baxter_kinematics.hpp"

namespace tandem::sim {

// A scripted push on the gripper (like the socketcan backend's hil_push): force_n ramps up
// linearly from start_s over ramp_s, holds, and ramps down to 0 at stop_s.
struct PushProfile {
  std::array<double, 3> force_n{0.0, 0.0, 0.0};  // URDF base frame (x forward), N
  double start_s = 0.0;
  double stop_s = 0.0;
  double ramp_s = 0.0;
  bool enabled() const { return force_n[0] != 0.0 || force_n[1] != 0.0 || force_n[2] != 0.0; }
  double share(double t_s) const;  // 0..1 of force_n at t_s
};
// nullptr when usable, else "push.field: expected ..." (a string literal).
const char* validate(const PushProfile& p);

struct JointPlantConfig {
  model::Arm arm = model::Arm::left;
  double gripper_offset_m = model::kGripperOffsetShortM;  // where the push acts
  double payload_kg = 0.0;                                // at the gripper, weighs too
  std::array<std::int8_t, hal::kJointsPerArm> polarity{1, 1, 1, 1, 1, 1, 1};
  PushProfile push;
};

class JointPlant {
 public:
  using Joints = std::array<canopen::DriveEmulator*, hal::kJointsPerArm>;
  // `joints`: s0 .. w2, DriveKind::joint, outliving the plant.
  JointPlant(const JointPlantConfig& config, const Joints& joints);

  // Puts every joint at q (URDF, rad), at rest.
  void set_position_rad(const model::JointVector& q);
  // Reads the joints' angles and rates (what position_rad() / velocity_radps() give).
  void read();
  // Reads the joints and sets the external torques for the coming interval; t_s is the push's
  // time (seconds on the push profile's clock; negative: before its origin, no push).
  void step(double t_s);
  // A world's torque on the joints (the table's pull, URDF frame), added from the next step on.
  void set_world_torque_nm(const model::JointVector& tau) { tau_world_ = tau; }

  // As of the last step (URDF frame).
  const model::JointVector& position_rad() const { return q_; }
  const model::JointVector& velocity_radps() const { return qd_; }
  const model::JointVector& external_torque_nm() const { return tau_ext_; }
  const Eigen::Vector3d& gripper_position_m() const { return gripper_m_; }
  const Eigen::Vector3d& push_force_n() const { return force_n_; }
  const JointPlantConfig& config() const { return config_; }

 private:
  JointPlantConfig config_;
  Joints joints_;
  model::JointVector q_ = model::JointVector::Zero();
  model::JointVector qd_ = model::JointVector::Zero();
  model::JointVector tau_world_ = model::JointVector::Zero();
  model::JointVector tau_ext_ = model::JointVector::Zero();
  Eigen::Vector3d gripper_m_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d force_n_ = Eigen::Vector3d::Zero();
};

// One interface's joint nodes as given on the command line: 7 ids = one arm, 14 = both arms
// (arm 0's s0..w2, then arm 1's). The first arm listed is the left (arm 0), the second the right.
struct JointBusSpec {
  hal::CanBus* bus = nullptr;
  std::string name;  // the interface: specs of the same name are on the same bus (one id space)
  std::vector<std::uint8_t> node_ids;
};

struct JointDriveSimConfig {
  // Effective inertia and viscous friction per joint (those of SimArmsConfig).
  hal::JointArray inertia_kgm2{1.2, 1.2, 0.35, 0.35, 0.06, 0.06, 0.02};
  hal::JointArray viscous_nms_per_rad{0.7, 0.7, 0.7, 0.7, 0.7, 0.7, 0.7};
  // Rated motor torque (0x6076) per joint: with the default gear of 100, 1000 per mille is the
  // URDF's effort limit (50 N m shoulder and elbow, 15 N m wrist).
  hal::JointArray rated_torque_nm{0.5, 0.5, 0.5, 0.5, 0.15, 0.15, 0.15};
  canopen::DriveParams drive{};  // the rest of every joint drive (kind is set to joint)
  std::array<std::array<std::int8_t, hal::kJointsPerArm>, hal::kArms> polarity{
      {{1, 1, 1, 1, 1, 1, 1}, {1, 1, 1, 1, 1, 1, 1}}};
  std::array<model::JointVector, hal::kArms> initial_q{model::JointVector::Zero(),
                                                       model::JointVector::Zero()};
  double gripper_offset_m = model::kGripperOffsetShortM;
  double payload_kg = 0.0;
  // On every gripper; its start_s / stop_s count from the first plant step at which every
  // drive of this sim was operation enabled (a push on an arm not yet under control tests
  // nothing, and how long start-up takes depends on the host: under TCG up to ~8 s).
  PushProfile push;
  std::int64_t plant_step_ns = 1'000'000;
  // The arm of the first bus's first 7 ids: 0 left, 1 right (then the specs hold one arm
  // only). One arm per process, e.g. one tandem-drive-sim per bus: the right arm's own gravity,
  // Jacobian, start pose and polarity.
  int first_arm = 0;
};

// The config with initial_q = sim::nominal_arm_configuration of each arm.
JointDriveSimConfig default_joint_drive_sim_config();

class JointDriveSim final : public ArmPlant {
 public:
  // nullptr and `error` ("--joint-bus NAME: expected ...") when the specs do not describe one
  // or two arms of 7 distinct node ids 1..127 per bus, or the config is unusable.
  // The same checks without building anything (bus may be nullptr): before opening sockets.
  static bool validate(const std::vector<JointBusSpec>& buses, const JointDriveSimConfig& config,
                       std::string& error);
  static std::unique_ptr<JointDriveSim> create(const std::vector<JointBusSpec>& buses,
                                               const JointDriveSimConfig& config,
                                               std::string& error);

  // A frame received on `from`: the drives on that bus get it (after advancing to now_ns).
  void on_frame(const hal::CanBus& from, const hal::CanFrame& f, std::int64_t now_ns);
  // Drives and plants up to now_ns (plant steps at plant_step_ns; time from 0, monotonic).
  // Each plant step: the drives to its time, the arms read, the attached world (if any)
  // advanced with those angles, then gravity, push and the world's torques set.
  void advance_to(std::int64_t now_ns);

  // The world the arms hold (the table and the human: hal/sim/sim_world.hpp, built on this
  // object as its ArmPlant), advanced at every plant step from then on. Only with both arms
  // in this process (false and `error` otherwise); nullptr detaches.
  bool attach_world(SimClock::Listener* world, std::string& error);
  // ArmPlant (both arms here): arm 0 left, 1 right; step() sets the world's torques only, the
  // drives integrate their joints themselves as time advances.
  const model::JointVector& position_rad(int arm) const override;
  const model::JointVector& velocity_radps(int arm) const override;
  void step(double dt_s,
            const std::array<model::JointVector, hal::kArms>& external_torque_nm) override;

  int arm_count() const { return static_cast<int>(plants_.size()); }
  // The i-th arm simulated (i = 0 is config.first_arm's; its config().arm says which).
  JointPlant& plant(int i) { return *plants_[static_cast<std::size_t>(i)]; }
  int drive_count() const { return static_cast<int>(drives_.size()); }
  canopen::DriveEmulator& drive(int i) { return *drives_[static_cast<std::size_t>(i)].drive; }
  const canopen::DriveEmulator& drive(int i) const {
    return *drives_[static_cast<std::size_t>(i)].drive;
  }
  int arm_of(int i) const { return drives_[static_cast<std::size_t>(i)].arm; }  // 0 left, 1 right
  const std::string& bus_name(int i) const { return drives_[static_cast<std::size_t>(i)].name; }
  // URDF angle of drive i (polarity applied).
  double drive_position_rad(int i) const;
  // Every drive of this sim operation enabled now.
  bool all_enabled() const;
  // The first plant step (ns on advance_to's clock) at which all_enabled() held, -1 until
  // then: the origin of the push profile's times (and of tandem-drive-sim's joint faults).
  std::int64_t enabled_at_ns() const { return enabled_at_ns_; }

 private:
  struct Slot {
    std::unique_ptr<canopen::DriveEmulator> drive;
    const hal::CanBus* bus = nullptr;
    std::string name;
    int arm = 0;
    std::int8_t polarity = 1;
  };
  JointDriveSim() = default;
  std::vector<Slot> drives_;
  std::vector<std::unique_ptr<JointPlant>> plants_;
  std::int64_t plant_step_ns_ = 1'000'000;
  std::int64_t next_plant_ns_ = 0;
  std::int64_t enabled_at_ns_ = -1;
  int first_arm_ = 0;
  SimClock::Listener* world_ = nullptr;
};

}  // namespace tandem::sim
