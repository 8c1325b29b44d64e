#pragma once
// The arms on CAN as the firmware drives them (arms.source: can): canopen::CanopenArmJoints over
// one SocketCAN bus per arm (or one shared), plus what the drives cannot know:
// - gravity compensation: each read() computes the arm's holding torques at the joint angles
//   just read (model/baxter_dynamics.hpp, the URDF's link inertials) and hands them to the CST
//   law for this tick's write() (torque mode; position-mode drives hold with their own gains);
// - the effort the HAL reports is the drives' torque minus that gravity: the torque beyond
//   holding the arm up, as the simulated arms report it (the monitor's interaction proxy);
//   only from a torque actual sampled since the joint's last enable / disable (see
//   subtract_gravity), never the braked 0 of the enabling cycle minus the whole gravity;
// - the enable decision: the joints follow the wheels' drive request (one safety decision for
//   the whole robot). The tick writes the arms before the base, so the joints see a new request
//   one tick (5 ms) after the wheels.
// read()/write() neither block nor allocate; start() is the masters' blocking start-up.
#include <memory>
#include <string>

#include "app/config.hpp"
#include "hal/arm_joints.hpp"
#include "hal/canopen/canopen_arm_joints.hpp"
#include "hal/socketcan/socketcan_bus.hpp"
#include "hal/wheel_base.hpp"

namespace tandem::app {

class CanArms final : public hal::ArmJoints {
 public:
  // nullptr with `error` ("<file>: 'arms.<side>.interface': ...") when a bus cannot be opened.
  static std::unique_ptr<CanArms> open(const Config& c, hal::Clock& clock, std::string& error);
  // The effort of `out` (as joints.read(arm, out) filled it) made the torque beyond gravity
  // g_nm: an enabled joint's torque actual minus g, only when that torque was sampled since the
  // drive entered operation enabled (joints.torque_measured; else read() left 0: nothing
  // measured yet, the drive's TPDO2 lags its statusword by a cycle); a joint that is not
  // enabled keeps its own torque (its brake carries the load). No allocation.
  static void subtract_gravity(const canopen::CanopenArmJoints& joints, int arm,
                               const hal::JointArray& g_nm, hal::JointState& out);

  bool start(std::string& error) { return joints_.start(error); }
  hal::Status read(int arm, hal::JointState& out) override;
  hal::Status write(int arm, const hal::JointCommand& cmd) override {
    return joints_.write(arm, cmd);
  }
  void set_request(hal::DriveRequest r) { joints_.set_request(r); }
  // Shutdown and the watchdog's stop: NMT stop to every joint on every arm bus (their
  // configured loss reaction then stops them). Thread-safe (SocketCAN send); frames not sent.
  int send_nmt_stop_all() const;
  void poll_links();
  const canopen::CanopenArmJoints& joints() const { return joints_; }
  // The buses, left first (one when both arms share it).
  int bus_count() const { return right_ ? 2 : 1; }
  socketcan::SocketCanBus& bus(int i) const { return i == 0 ? *left_ : *right_; }

 private:
  CanArms(const Config& c, hal::Clock& clock, std::unique_ptr<socketcan::SocketCanBus> left,
          std::unique_ptr<socketcan::SocketCanBus> right);

  std::unique_ptr<socketcan::SocketCanBus> left_, right_;  // right_ null: one shared bus
  canopen::CanopenArmJoints joints_;
  bool torque_mode_;
};

// The wheels as the tick sees them, passing each command's drive request on to the arms.
class RequestToArms final : public hal::WheelBase {
 public:
  RequestToArms(hal::WheelBase& wheels, CanArms& arms) : wheels_(wheels), arms_(arms) {}
  hal::Status read(hal::WheelBaseState& out) override { return wheels_.read(out); }
  hal::Status write(const hal::WheelCommand& cmd) override {
    arms_.set_request(cmd.request);
    return wheels_.write(cmd);
  }

 private:
  hal::WheelBase& wheels_;
  CanArms& arms_;
};

}  // namespace tandem::app
