#pragma once
// The `socketcan` backend: the four wheel drives on a real CAN interface (CanopenWheelBase over
// socketcan::SocketCanBus), arms simulated (sim::SimArms holding the nominal grasp pose, with no
// table or human attached; optionally pushed by the scripted force of the config's hil_push
// block, so that follow mode commands wheel motion), wall clock. For bench tests against drives or
// tandem-drive-sim on vcan; `config/vcan.yaml` (backend: socketcan, chosen by make_backend()). The
// master judges the drives' heartbeats with can.heartbeat_consumer_ms (the in-memory default, 35
// ms, is the simulator's) and, on both backends, their TPDO1 age with safety.max_tpdo_age_ms.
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
