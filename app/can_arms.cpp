#include "app/can_arms.hpp"

#include "app/canopen_config.hpp"
#include "hal/canopen/master.hpp"
#include "hal/canopen/rx_ids.hpp"
#include "model/baxter_dynamics.hpp"

namespace tandem::app {
namespace {

// The arm joints' master: node ids, mode, units and 0x6072 from the arms section; timing,
// heartbeats and the drives' reaction to a lost master as for the wheels (one robot, one loss
// reaction); `heartbeat_timeout_ns` is how late a joint's heartbeat may be.
canopen::ArmJointsConfig arm_joints_config(const Config& c, std::int64_t heartbeat_timeout_ns) {
  canopen::ArmJointsConfig a;
  a.mode = c.arms.mode;
  for (std::size_t arm = 0; arm < hal::kArms; ++arm) {
    const ArmBusConfig& b = c.arms.bus[arm];
    for (std::size_t j = 0; j < hal::kJointsPerArm && j < b.node_ids.size(); ++j) {
      a.node_ids[arm][j] = static_cast<std::uint8_t>(b.node_ids[j]);
      canopen::JointDriveUnits& u = a.units[arm][j];
      u.increments_per_rev = c.arms.increments_per_rev;
      u.gear_ratio = c.arms.gear_ratio;
      u.polarity = static_cast<std::int8_t>(b.polarity[j]);
      a.max_torque_per_mille[arm][j] = static_cast<std::uint16_t>(c.arms.max_torque_per_mille);
    }
  }
  canopen::MasterConfig m = master_config(c);
  m.drive_heartbeat_timeout_ns = heartbeat_timeout_ns;
  a.bus = canopen::wheel_bus_config(m);
  // A joint's TPDO1 is stale at the monitor's own joint age limit.
  a.bus.tpdo_stale_ns = c.safety.max_joint_age_ns;
  return a;
}

std::unique_ptr<socketcan::SocketCanBus> open_arm_bus(const Config& c, std::size_t first, bool both,
                                                      std::string& error) {
  std::vector<std::uint8_t> nodes;
  for (std::size_t a = first; a < (both ? 2u : first + 1); ++a) {
    for (int n : c.arms.bus[a].node_ids) nodes.push_back(static_cast<std::uint8_t>(n));
  }
  socketcan::SocketCanOptions o;
  o.interface = c.arms.bus[first].interface;
  o.rx_ids = canopen::master_rx_ids(nodes);
  auto bus = socketcan::SocketCanBus::open(o, error);
  if (!bus) {
    error = c.source + ": 'arms." + (first == 0 ? "left" : "right") + ".interface': " + error;
  }
  return bus;
}

}  // namespace

std::unique_ptr<CanArms> CanArms::open(const Config& c, hal::Clock& clock, std::string& error) {
  const bool shared = c.arms.bus[0].interface == c.arms.bus[1].interface;
  auto left = open_arm_bus(c, 0, shared, error);
  if (!left) return nullptr;
  std::unique_ptr<socketcan::SocketCanBus> right;
  if (!shared) {
    right = open_arm_bus(c, 1, false, error);
    if (!right) return nullptr;
  }
  return std::unique_ptr<CanArms>(new CanArms(c, clock, std::move(left), std::move(right)));
}

CanArms::CanArms(const Config& c, hal::Clock& clock, std::unique_ptr<socketcan::SocketCanBus> left,
                 std::unique_ptr<socketcan::SocketCanBus> right)
    : left_(std::move(left)),
      right_(std::move(right)),
      // A joint's heartbeat is judged like a wheel's on the real bus: the consumer time the
      // drives use for the master's (can.heartbeat_consumer_ms).
      joints_(
          *left_, right_.get(), clock,
          arm_joints_config(c, static_cast<std::int64_t>(c.can.heartbeat_consumer_ms) * 1'000'000)),
      torque_mode_(c.arms.mode == canopen::JointMode::torque) {}

hal::Status CanArms::read(int arm, hal::JointState& out) {
  const hal::Status s = joints_.read(arm, out);
  if (torque_mode_ && s != hal::Status::invalid_arg) {
    // Gravity at the angles just measured; a failed read leaves the last value, and the
    // monitor stops the robot on the failure anyway.
    bool finite = true;
    for (double q : out.position_rad) finite = finite && std::isfinite(q);
    if (finite) {
      const model::JointVector g = model::gravity_torque_nm(
          static_cast<model::Arm>(arm), model::to_joint_vector(out.position_rad));
      hal::JointArray tau{};
      for (int j = 0; j < hal::kJointsPerArm; ++j) tau[static_cast<std::size_t>(j)] = g(j);
      subtract_gravity(joints_, arm, tau, out);
      joints_.set_gravity_nm(arm, tau);
    }
  }
  return s;
}

void CanArms::subtract_gravity(const canopen::CanopenArmJoints& joints, int arm,
                               const hal::JointArray& g_nm, hal::JointState& out) {
  for (int j = 0; j < hal::kJointsPerArm; ++j) {
    const auto k = static_cast<std::size_t>(j);
    // The HAL's effort is the torque beyond holding the arm up (what the monitor bounds as the
    // interaction-force proxy, as the simulated arms report it): an enabled drive's 0x6077
    // includes the gravity its motor carries; a disabled one's brake carries it. A torque
    // actual from before the enable (or none yet) carries no gravity: nothing to take off.
    if (joints.joint_status(arm, j).state == hal::DriveState::operation_enabled &&
        joints.torque_measured(arm, j)) {
      out.effort_nm[k] -= g_nm[k];
    }
  }
}

int CanArms::send_nmt_stop_all() const {
  int failed = canopen::CanopenWheelBase::send_nmt_stop_all(*left_);
  if (right_) failed += canopen::CanopenWheelBase::send_nmt_stop_all(*right_);
  return failed;
}

void CanArms::poll_links() {
  left_->poll_link();
  if (right_) right_->poll_link();
}

}  // namespace tandem::app
