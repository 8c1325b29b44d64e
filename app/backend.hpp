#pragma once
#include <memory>
#include <string>

#include "app/config.hpp"
#include "app/tick.hpp"
#include "app/watchdog.hpp"
#include "hal/arm_joints.hpp"
#include "hal/canopen/master.hpp"
#include "hal/clock.hpp"
#include "hal/operator_input.hpp"
#include "hal/wheel_base.hpp"

namespace tandem::app {

// The hardware (or its simulation) as the firmware process needs it: the three HAL seams, the
// blocking start-up, the watchdog's independent stop path and the orderly shutdown.
class RobotBackend {
 public:
  virtual ~RobotBackend() = default;
  virtual const char* name() const = 0;
  virtual hal::Clock& loop_clock() = 0;
  virtual hal::ArmJoints& arms() = 0;
  virtual hal::WheelBase& base() = 0;
  // True when simulated time only moves inside the loop's sleeps (no real-time meaning).
  virtual bool lockstep() const = 0;
  // Blocking start-up before the loop (CANopen boot-up, SDO configuration, NMT start).
  virtual bool start(std::string& error) = 0;
  // What the watchdog thread calls; must not need the loop.
  virtual EmergencyStop& emergency_stop() = 0;
  // Loop thread, before each tick.
  virtual void before_tick() {}
  virtual const ReferenceVelocity* reference() const { return nullptr; }
  // After the loop: drives disabled and stopped (NMT), nothing left moving.
  virtual void shutdown() = 0;
  // The CANopen master of the wheel bus, for another node on that bus (the operator's panel);
  // nullptr when there is none to share.
  virtual canopen::CanopenWheelBase* wheel_bus_master() { return nullptr; }
  // Simulation: the simulated person at the robot (operator.input: scripted), who arms it at
  // arm_at_s; nullptr when the backend has none (real drives are armed by a real person).
  virtual std::unique_ptr<hal::OperatorInput> scripted_operator(const OperatorConfig& config) {
    (void)config;
    return nullptr;
  }
  // Simulation: the run's natural length and how far the table ended from the plan's goal.
  virtual double plan_duration_s() const { return 0.0; }
  virtual bool goal_error_m(double& out) const {
    (void)out;
    return false;
  }
};

// The backend named by c.backend, configured from c; nullptr with `error` when it cannot be
// built. `realtime` paces a simulation with the wall clock instead of lockstep.
std::unique_ptr<RobotBackend> make_backend(const Config& c, bool realtime, std::string& error);

}  // namespace tandem::app
