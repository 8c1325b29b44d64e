#pragma once
// The CANopen master's settings and the wheel bus's load, both as the config states them: one
// mapping shared by every backend that drives the wheels over CANopen (simulated or SocketCAN)
// and by check-config, so that what is checked is what runs.
#include "app/config.hpp"
#include "hal/canopen/bus_load.hpp"
#include "hal/canopen/master.hpp"

namespace tandem::app {

canopen::MasterConfig master_config(const Config& c);

// The panel's TPDO1 event timer and heartbeat period the load assumes (the emulated panel's,
// hal/canopen/input_node.hpp; a real panel configured slower only lowers the load).
inline constexpr double kPanelPeriodS = 0.05;

// The wheel bus (can.interface) at can.bitrate_kbps with the drives and, if configured, the
// operator's panel on it.
canopen::BusLoad wheel_bus_load(const Config& c);

}  // namespace tandem::app
