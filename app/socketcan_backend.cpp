#include "app/socketcan_backend.hpp"

#include <algorithm>
#include <cinttypes>
#include <cstdio>

#include "app/backend_registry.hpp"
#include "app/can_arms.hpp"
#include "app/can_estop.hpp"
#include "app/canopen_config.hpp"
#include "app/posix_clock.hpp"
#include "hal/canopen/master.hpp"
#include "hal/canopen/rx_ids.hpp"
#include "hal/sim/sim_arms.hpp"
#include "hal/sim/sim_world.hpp"
#include "hal/socketcan/error_frame.hpp"
#include "hal/socketcan/socketcan_bus.hpp"
#include "model/baxter_kinematics.hpp"

namespace tandem::app {
namespace {

// On a real bus the master judges the drives with the limits the config states, not with the
// in-memory defaults: the drives' heartbeats are consumed with the same time the drives use for
// the master's (can.heartbeat_consumer_ms, derived from can.master_heartbeat_ms and
// can.master_loss_reaction.missed_heartbeats; CiA 301 practice), and a TPDO1 is stale at the
// safety monitor's safety.max_tpdo_age_ms (one limit for one thing). A drive that goes silent is
// caught by the TPDO age first (20 ms in config/vcan.yaml); the heartbeat is the NMT-state check.
canopen::MasterConfig socketcan_master_config(const Config& c) {
  canopen::MasterConfig m = master_config(c);
  m.drive_heartbeat_timeout_ns = static_cast<std::int64_t>(c.can.heartbeat_consumer_ms) * 1'000'000;
  return m;
}

// The watchdog's stop with the arms on CAN: the wheels' quick stop and NMT stop, then NMT stop
// on every arm bus (the joints' configured loss reaction stops them; SocketCAN send() is
// thread-safe).
class RobotEmergencyStop final : public EmergencyStop {
 public:
  RobotEmergencyStop(EmergencyStop& wheels, const CanArms& arms) : wheels_(wheels), arms_(arms) {}
  int engage() override { return wheels_.engage() + arms_.send_nmt_stop_all(); }

 private:
  EmergencyStop& wheels_;
  const CanArms& arms_;
};

class SocketCanBackend final : public RobotBackend {
 public:
  SocketCanBackend(const Config& c, std::unique_ptr<socketcan::SocketCanBus> bus)
      : bus_(std::move(bus)),
        substep_ns_(c.sim.substep_ns),
        push_(c.hil_push),
        gripper_offset_m_(c.estimator.gripper_offset_m),
        arms_(clock_, sim::SimArmsConfig{},
              {sim::nominal_arm_configuration(model::Arm::left),
               sim::nominal_arm_configuration(model::Arm::right)}),
        master_(*bus_, clock_, socketcan_master_config(c)),
        estop_(*bus_, master_.config()) {}

  // arms.source: can: the joints' buses, on this backend's clock; false with `error` when one
  // cannot be opened.
  bool attach_arms(const Config& c, std::string& error) {
    can_arms_ = CanArms::open(c, clock_, error);
    if (!can_arms_) return false;
    base_ = std::make_unique<RequestToArms>(master_, *can_arms_);
    robot_estop_ = std::make_unique<RobotEmergencyStop>(estop_, *can_arms_);
    return true;
  }

  const char* name() const override { return "socketcan"; }
  hal::Clock& loop_clock() override { return clock_; }
  hal::ArmJoints& arms() override {
    return can_arms_ ? static_cast<hal::ArmJoints&>(*can_arms_) : arms_;
  }
  hal::WheelBase& base() override { return base_ ? static_cast<hal::WheelBase&>(*base_) : master_; }
  bool lockstep() const override { return false; }
  bool start(std::string& error) override {
    if (!master_.start(error)) return false;
    if (can_arms_ && !can_arms_->start(error)) return false;
    last_arm_ns_ = clock_.now_ns();
    start_ns_ = last_arm_ns_;
    return true;
  }
  EmergencyStop& emergency_stop() override {
    return robot_estop_ ? static_cast<EmergencyStop&>(*robot_estop_) : estop_;
  }
  canopen::CanopenWheelBase* wheel_bus_master() override { return &master_; }

  void before_tick() override {
    bus_->poll_link();
    if (can_arms_) {
      can_arms_->poll_links();
      return;
    }
    // Simulated arms: physics up to now. Nothing holds the other end; the only external torque is
    // the scripted push (hil_push), if configured.
    const std::int64_t now = clock_.now_ns();
    std::array<model::JointVector, hal::kArms> tau_ext{model::JointVector::Zero(),
                                                       model::JointVector::Zero()};
    // Catch-up is bounded: after a stall the simulated arms jump over what is beyond
    // kMaxCatchUpSteps substeps (counted) instead of one tick integrating seconds of physics.
    if ((now - last_arm_ns_) / substep_ns_ > kMaxCatchUpSteps) {
      const std::int64_t keep = kMaxCatchUpSteps * substep_ns_;
      catch_up_skipped_ns_ += now - last_arm_ns_ - keep;
      last_arm_ns_ = now - keep;
    }
    while (now - last_arm_ns_ >= substep_ns_) {
      if (push_.enabled()) {
        push_torques(static_cast<double>(last_arm_ns_ - start_ns_) * 1e-9, tau_ext);
      }
      arms_.step(static_cast<double>(substep_ns_) * 1e-9, tau_ext);
      last_arm_ns_ += substep_ns_;
    }
  }

  void shutdown() override {
    const hal::WheelCommand off;  // zero velocities, disable
    const hal::JointCommand limp;  // zero stiffness and damping: no torque beyond gravity's
    if (can_arms_) can_arms_->set_request(hal::DriveRequest::disable);
    for (int i = 0; i < 4; ++i) {
      if (can_arms_) {
        for (int a = 0; a < hal::kArms; ++a) can_arms_->write(a, limp);
      }
      master_.write(off);
      clock_.sleep_until_ns(clock_.now_ns() + master_.config().sync_period_ns);
    }
    master_.send_nmt_stop_all();
    if (can_arms_) can_arms_->send_nmt_stop_all();
    socketcan::BusEvent e;
    char classes[96];
    while (bus_->next_event(e)) {
      std::fprintf(stderr, "socketcan %s: %s %s -> %s (%s) at %.3f s\n", bus_->interface().c_str(),
                   socketcan::to_string(e.kind), hal::to_string(e.from), hal::to_string(e.to),
                   socketcan::describe_error_classes(e.error_class, classes, sizeof(classes)),
                   static_cast<double>(e.time_ns) * 1e-9);
    }
    // One line for scripts (the HIL harness counts SYNCs against it): syncs and tx_failed are
    // the master's, the rest the bus's; the 4 shutdown periods above are included.
    const hal::BusCounters bc = bus_->counters();
    const canopen::MasterCounters& mc = master_.counters();
    std::fprintf(stderr,
                 "socketcan %s: syncs=%" PRIu64 " tx_failed=%" PRIu64 " tx=%" PRIu64 " rx=%" PRIu64
                 " tx_dropped=%" PRIu64 " tx_queue_full=%" PRIu64 " rx_dropped=%" PRIu64
                 " error_frames=%" PRIu64 " events_lost=%" PRIu64 " rx_budget_hits=%" PRIu64
                 " error_budget_hits=%" PRIu64 " catch_up_skipped_ms=%.1f\n",
                 bus_->interface().c_str(), mc.syncs, mc.tx_failed, bc.tx_frames, bc.rx_frames,
                 bc.tx_dropped, bc.tx_queue_full, bc.rx_dropped, bc.error_frames,
                 bus_->events_lost(), mc.rx_budget_hits, bc.error_budget_hits,
                 static_cast<double>(catch_up_skipped_ns_) * 1e-6);
    for (int i = 0; can_arms_ && i < can_arms_->bus_count(); ++i) {
      const socketcan::SocketCanBus& b = can_arms_->bus(i);
      const hal::BusCounters ac = b.counters();
      const canopen::MasterCounters& am = can_arms_->joints().master(i).counters();
      std::fprintf(
          stderr,
          "socketcan %s: arm bus syncs=%" PRIu64 " tx_failed=%" PRIu64 " tx=%" PRIu64 " rx=%" PRIu64
          " rx_dropped=%" PRIu64 " error_frames=%" PRIu64 " torque_saturations=%" PRIu64 "\n",
          b.interface().c_str(), am.syncs, am.tx_failed, ac.tx_frames, ac.rx_frames, ac.rx_dropped,
          ac.error_frames, can_arms_->joints().counters().torque_saturations);
    }
  }

 private:
  // Share of hil_push.force_n at t_s after start(): linear ramps up from start_s, down to stop_s.
  double push_share(double t_s) const {
    if (t_s <= push_.start_s || t_s >= push_.stop_s) return 0.0;
    if (push_.ramp_s <= 0.0) return 1.0;
    const double up = (t_s - push_.start_s) / push_.ramp_s;
    const double down = (push_.stop_s - t_s) / push_.ramp_s;
    return std::min(1.0, std::min(up, down));
  }
  // The push enters each arm as tau = J^T F (J: gripper Jacobian at the current joint angles,
  // linear rows, URDF base frame), as the world's grasp force does in the sim backend.
  void push_torques(double t_s, std::array<model::JointVector, hal::kArms>& tau) const {
    const double share = push_share(t_s);
    const Eigen::Vector3d f(share * push_.force_n[0], share * push_.force_n[1],
                            share * push_.force_n[2]);
    for (int a = 0; a < hal::kArms; ++a) {
      model::ArmPose pose;
      model::Jacobian6x7 jac;
      model::gripper_pose_and_jacobian(static_cast<model::Arm>(a), arms_.position_rad(a),
                                       gripper_offset_m_, pose, jac);
      tau[static_cast<std::size_t>(a)] = jac.topRows<3>().transpose() * f;
    }
  }

  PosixClock clock_;
  std::unique_ptr<socketcan::SocketCanBus> bus_;
  std::int64_t substep_ns_;
  HilPushConfig push_;
  double gripper_offset_m_;
  std::int64_t last_arm_ns_ = 0;
  static constexpr std::int64_t kMaxCatchUpSteps = 20;  // 20 ms of arm physics per tick at most
  std::int64_t catch_up_skipped_ns_ = 0;
  std::int64_t start_ns_ = 0;
  sim::SimArms arms_;
  canopen::CanopenWheelBase master_;
  CanEmergencyStop estop_;  // SocketCAN send() is thread-safe: the watchdog sends at once
  // arms.source: can: the joints on their buses, the wheels passing the drive request on to
  // them, and the stop that reaches both (null with simulated arms).
  std::unique_ptr<CanArms> can_arms_;
  std::unique_ptr<RequestToArms> base_;
  std::unique_ptr<RobotEmergencyStop> robot_estop_;
};

}  // namespace

std::unique_ptr<RobotBackend> make_socketcan_backend(const Config& c, bool realtime,
                                                     std::string& error) {
  (void)realtime;  // always wall-clock paced
  if (c.can.node_ids.size() != hal::kWheels) {
    error = c.source + ": 'can.node_ids': expected 4 node ids";
    return nullptr;
  }
  std::vector<std::uint8_t> nodes;
  for (int n : c.can.node_ids) nodes.push_back(static_cast<std::uint8_t>(n));
  socketcan::SocketCanOptions o;
  o.interface = c.can.interface;
  o.rx_ids = canopen::master_rx_ids(nodes);
  if (const int p = c.operator_input.panel_node_id; p != 0) {  // the operator's panel
    o.rx_ids.push_back(canopen::kCobTpdo1 + static_cast<std::uint32_t>(p));
    o.rx_ids.push_back(canopen::kCobHeartbeat + static_cast<std::uint32_t>(p));
  }
  auto bus = socketcan::SocketCanBus::open(o, error);
  if (!bus) {
    error = c.source + ": 'can.interface': " + error;
    return nullptr;
  }
  auto backend = std::make_unique<SocketCanBackend>(c, std::move(bus));
  if (c.arms.source == ArmsSource::can && !backend->attach_arms(c, error)) return nullptr;
  return backend;
}

void register_socketcan_backend() {
  register_backend({Backend::socketcan, make_socketcan_backend, nullptr});
}

}  // namespace tandem::app
