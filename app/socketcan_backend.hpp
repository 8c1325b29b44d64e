#pragma once
// The `socketcan` backend: the four wheel drives on a real CAN interface (CanopenWheelBase over
// socketcan::SocketCanBus), wall clock, and the arms as arms.source says:
// - can: every joint a CiA 402 drive on the arm buses (app/can_arms.hpp: CanopenArmJoints with
//   gravity compensation from the robot model, enabled with the wheels) - the robot;
// - simulated: arms simulated inside the firmware process (bench tests of the wheel bus against
//   drives or tandem-drive-sim). Only tandem-sim has them (app/sim/socketcan_sim_arms.hpp hands
//   them in as a SimulatedArms); the production `tandem` links no simulation code and refuses
//   such a config when it is loaded, naming the file, 'arms.source' and tandem-sim.
// `config/robot.yaml` (arms on CAN) and `config/vcan.yaml` (simulated arms). The master judges
// the drives' heartbeats with can.heartbeat_consumer_ms (the in-memory default, 35 ms, is the
// simulator's) and, on both backends, their TPDO1 age with safety.max_tpdo_age_ms.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "app/backend.hpp"
#include "hal/arm_joints.hpp"
#include "hal/clock.hpp"

namespace tandem::app {

// Arms simulated in the firmware process, for arms.source: simulated (tandem-sim only).
class SimulatedArms {
 public:
  virtual ~SimulatedArms() = default;
  virtual hal::ArmJoints& arms() = 0;
  virtual void start(std::int64_t now_ns) = 0;
  // Physics up to now_ns, before each tick (on the loop thread, no allocation).
  virtual void advance_to(std::int64_t now_ns) = 0;
  // Physics skipped after stalls (bounded catch-up), for the end-of-run line.
  virtual double catch_up_skipped_ms() const = 0;
};
// The arms on `clock` (the backend's wall clock).
using SimulatedArmsFactory = std::unique_ptr<SimulatedArms> (*)(const Config& c, hal::Clock& clock);

// nullptr with `error` (naming c.source, the key and the interface/errno) when the interface
// cannot be opened or the config does not fit (arms.source: simulated without `sim_arms`).
std::unique_ptr<RobotBackend> make_socketcan_backend(const Config& c, bool realtime,
                                                     std::string& error,
                                                     SimulatedArmsFactory sim_arms = nullptr);
// The production check: arms.source: simulated is not in this binary
// ("<file>: 'arms.source': simulated ... tandem-sim ...").
void check_socketcan_config(const Config& c, std::vector<std::string>& errors);
// Adds it to the binary's backends (app/backend_registry.hpp): the production firmware's main().
// Arms on CAN only; tandem-sim registers its own entry with simulated arms.
void register_socketcan_backend();

}  // namespace tandem::app
