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
#include "hal/socketcan/error_frame.hpp"
#include "hal/socketcan/socketcan_bus.hpp"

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
        master_(*bus_, clock_, socketcan_master_config(c)),
        estop_(*bus_, master_.config()) {}

  // arms.source: simulated (tandem-sim): the arms in this process.
  void attach_simulated_arms(const Config& c, SimulatedArmsFactory make) {
    sim_arms_ = make(c, clock_);
  }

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
    return can_arms_ ? static_cast<hal::ArmJoints&>(*can_arms_) : sim_arms_->arms();
  }
  hal::WheelBase& base() override { return base_ ? static_cast<hal::WheelBase&>(*base_) : master_; }
  bool lockstep() const override { return false; }
  bool start(std::string& error) override {
    if (!master_.start(error)) return false;
    if (can_arms_ && !can_arms_->start(error)) return false;
    if (sim_arms_) sim_arms_->start(clock_.now_ns());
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
    sim_arms_->advance_to(clock_.now_ns());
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
                 sim_arms_ ? sim_arms_->catch_up_skipped_ms() : 0.0);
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
  PosixClock clock_;
  std::unique_ptr<socketcan::SocketCanBus> bus_;
  canopen::CanopenWheelBase master_;
  CanEmergencyStop estop_;  // SocketCAN send() is thread-safe: the watchdog sends at once
  // arms.source: can: the joints on their buses, the wheels passing the drive request on to
  // them, and the stop that reaches both (null with simulated arms).
  std::unique_ptr<CanArms> can_arms_;
  std::unique_ptr<RequestToArms> base_;
  std::unique_ptr<RobotEmergencyStop> robot_estop_;
  std::unique_ptr<SimulatedArms> sim_arms_;  // arms.source: simulated (tandem-sim only)
};

std::string simulated_arms_refused(const Config& c) {
  return c.source +
         ": 'arms.source': simulated arms are not in this binary (the production firmware "
         "links no simulation code); expected 'can' (every joint a CiA 402 drive, as in "
         "config/robot.yaml), or run the same config with tandem-sim, which has them";
}

}  // namespace

void check_socketcan_config(const Config& c, std::vector<std::string>& errors) {
  if (c.arms.source == ArmsSource::simulated) errors.push_back(simulated_arms_refused(c));
}

std::unique_ptr<RobotBackend> make_socketcan_backend(const Config& c, bool realtime,
                                                     std::string& error,
                                                     SimulatedArmsFactory sim_arms) {
  (void)realtime;  // always wall-clock paced
  if (c.arms.source == ArmsSource::simulated && sim_arms == nullptr) {
    error = simulated_arms_refused(c);
    return nullptr;
  }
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
  if (c.arms.source == ArmsSource::simulated) backend->attach_simulated_arms(c, sim_arms);
  return backend;
}

void register_socketcan_backend() {
  register_backend({Backend::socketcan,
                    [](const Config& c, bool realtime, std::string& error) {
                      return make_socketcan_backend(c, realtime, error);
                    },
                    check_socketcan_config});
}

}  // namespace tandem::app
