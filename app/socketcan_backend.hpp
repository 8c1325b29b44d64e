#pragma once
// The `socketcan` backend: the four wheel drives on a real CAN interface (CanopenWheelBase over
// socketcan::SocketCanBus), wall clock, and the arms as arms.source says:
// - can: every joint a CiA 402 drive on the arm buses (app/can_arms.hpp: CanopenArmJoints with
//   gravity compensation from the robot model, enabled with the wheels) - the robot;
// - simulated: sim::SimArms inside the firmware holding the nominal grasp pose, nothing attached,
//   optionally pushed by the scripted force of the config's hil_push block so that follow mode
//   commands wheel motion - bench tests of the wheel bus against drives or tandem-drive-sim.
// `config/robot.yaml` (arms on CAN) and `config/vcan.yaml` (simulated arms). The master judges
// the drives' heartbeats with can.heartbeat_consumer_ms (the in-memory default, 35 ms, is the
// simulator's) and, on both backends, their TPDO1 age with safety.max_tpdo_age_ms.
#include <memory>
#include <string>

#include "app/backend.hpp"

namespace tandem::app {

// nullptr with `error` (naming c.source, the key and the interface/errno) when the interface
// cannot be opened or the config does not fit.
std::unique_ptr<RobotBackend> make_socketcan_backend(const Config& c, bool realtime,
                                                     std::string& error);
// Adds it to the binary's backends (app/backend_registry.hpp): the production firmware's main().
void register_socketcan_backend();

}  // namespace tandem::app
