#include "app/canopen_config.hpp"

namespace tandem::app {

canopen::MasterConfig master_config(const Config& c) {
  canopen::MasterConfig m;
  for (std::size_t i = 0; i < m.node_ids.size() && i < c.can.node_ids.size(); ++i) {
    m.node_ids[i] = static_cast<std::uint8_t>(c.can.node_ids[i]);
  }
  m.sync_period_ns = c.loop.period_ns;
  m.master_heartbeat_ms = static_cast<std::uint16_t>(c.can.master_heartbeat_ms);
  m.drive_consumer_timeout_ms = static_cast<std::uint16_t>(c.can.heartbeat_consumer_ms);
  m.abort_connection = c.can.master_loss_reaction.abort_connection;
  m.comm_error = c.can.master_loss_reaction.comm_error;
  m.sdo_timeout_ns = static_cast<std::int64_t>(c.can.sdo_timeout_ms) * 1'000'000;
  // The master's own clamp is the monitor's (one limit): a command inside the filter is never
  // refused as invalid, which the monitor would rightly call a fault.
  m.max_velocity_radps = c.safety.max_wheel_speed_radps;
  // Likewise a TPDO1 is stale at the monitor's own age limit (before: 2.5 periods in the
  // simulation, so the base went stale before the monitor's drive check could name the drive).
  m.tpdo_stale_ns = c.safety.max_tpdo_age_ns;
  return m;
}

canopen::BusLoad wheel_bus_load(const Config& c) {
  return canopen::wheel_bus_load(master_config(c), c.can.bitrate_kbps * 1e3,
                                 c.operator_input.panel_node_id != 0 ? kPanelPeriodS : 0.0);
}

}  // namespace tandem::app
