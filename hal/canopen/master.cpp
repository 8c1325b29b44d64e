#include "hal/canopen/master.hpp"

#include <algorithm>
#include <cmath>

namespace tandem::canopen {
namespace {

// What only the wheels have: polarity and units. The rest is the generic master's to check.
bool wheel_config_error(const MasterConfig& c, std::string& error) {
  for (int i = 0; i < hal::kWheels; ++i) {
    const int p = c.polarity[static_cast<std::size_t>(i)];
    if (p != 1 && p != -1) {
      error = "MasterConfig.polarity[" + std::to_string(i) + "] = " + std::to_string(p) +
              ": expected +1 or -1";
      return true;
    }
  }
  if (!(c.velocity_unit_radps > 0.0) || !(c.position_unit_rad > 0.0)) {
    error = "MasterConfig.velocity_unit_radps / position_unit_rad: expected > 0";
    return true;
  }
  return false;
}

}  // namespace

BusConfig wheel_bus_config(const MasterConfig& c) {
  BusConfig b;
  b.drives = hal::kWheels;
  for (int i = 0; i < hal::kWheels; ++i)
    b.node_ids[static_cast<std::size_t>(i)] = c.node_ids[static_cast<std::size_t>(i)];
  b.profile = DriveProfile::velocity;
  b.velocity_mode = c.mode;
  b.config_name = "MasterConfig";
  b.role = "wheel";
  b.sync_period_ns = c.sync_period_ns;
  b.master_node_id = c.master_node_id;
  b.master_heartbeat_ms = c.master_heartbeat_ms;
  b.drive_heartbeat_ms = c.drive_heartbeat_ms;
  b.drive_consumer_timeout_ms = c.drive_consumer_timeout_ms;
  b.abort_connection = c.abort_connection;
  b.comm_error = c.comm_error;
  b.drive_heartbeat_timeout_ns = c.drive_heartbeat_timeout_ns;
  b.tpdo_stale_ns = c.tpdo_stale_ns;
  b.sdo_timeout_ns = c.sdo_timeout_ns;
  b.sdo_retries = c.sdo_retries;
  b.max_rx_frames_per_read = c.max_rx_frames_per_read;
  b.boot_timeout_ns = c.boot_timeout_ns;
  b.poll_ns = c.poll_ns;
  b.reset_node = c.reset_node;
  b.fault_reset_retry_ns = c.fault_reset_retry_ns;
  return b;
}

namespace {
MasterConfig with_stale_default(MasterConfig c) {
  if (c.tpdo_stale_ns <= 0) c.tpdo_stale_ns = c.sync_period_ns * 5 / 2;
  return c;
}
}  // namespace

CanopenWheelBase::CanopenWheelBase(hal::CanBus& bus, hal::Clock& clock, const MasterConfig& config)
    : bus_(bus),
      clock_(clock),
      config_(with_stale_default(config)),
      core_(bus, clock, wheel_bus_config(config_)) {}

bool CanopenWheelBase::start(std::string& error) {
  if (wheel_config_error(config_, error)) return false;
  return core_.start(error);
}

hal::Status CanopenWheelBase::read(hal::WheelBaseState& out) {
  core_.poll();
  const std::int64_t now = clock_.now_ns();
  // The reading is as old as its oldest wheel: the newest TPDO1 of the drive heard from last
  // (0 before every drive has sent one), so the monitor's max_base_age_ms means what it says.
  out.stamp_ns = now;
  for (int w = 0; w < hal::kWheels; ++w) {
    const DriveReading& r = core_.reading(w);
    out.stamp_ns = std::min(out.stamp_ns, r.tpdo1_seen ? r.last_tpdo1_ns : 0);
  }
  hal::Status status = core_.bus_ok() ? hal::Status::ok : hal::Status::failed;
  for (int w = 0; w < hal::kWheels; ++w) {
    const auto i = static_cast<std::size_t>(w);
    const DriveReading& r = core_.reading(w);
    const double sign = config_.polarity[i];
    out.velocity_radps[i] = sign * r.velocity * config_.velocity_unit_radps;
    out.position_rad[i] = sign * r.position * config_.position_unit_rad;
    const hal::Status s = core_.status(w, now, out.drive[i]);
    if (s == hal::Status::failed) {
      status = hal::Status::failed;
    } else if (s == hal::Status::stale && status == hal::Status::ok) {
      status = hal::Status::stale;
    }
  }
  return status;
}

hal::Status CanopenWheelBase::write(const hal::WheelCommand& cmd) {
  if (!core_.started()) return hal::Status::failed;
  const std::int64_t now = clock_.now_ns();
  hal::Status status = hal::Status::ok;
  std::array<double, hal::kWheels> v = cmd.velocity_radps;
  for (double x : v) {
    if (!std::isfinite(x)) {
      v.fill(0.0);
      status = hal::Status::invalid_arg;
      break;
    }
  }
  for (double& x : v) {
    // A relative tolerance: a command scaled to exactly the limit may round 1 ulp above it.
    if (std::fabs(x) > config_.max_velocity_radps * (1.0 + 1e-9)) {
      x = x > 0.0 ? config_.max_velocity_radps : -config_.max_velocity_radps;
      status = hal::Status::invalid_arg;
    }
  }
  int failures = 0;
  for (int w = 0; w < hal::kWheels; ++w) {
    const auto i = static_cast<std::size_t>(w);
    const std::uint16_t c = core_.controlword(w, cmd.request, now);
    // A velocity reaches the drive only while it is enabled: no jump when it gets enabled.
    const std::int32_t target =
        core_.enabled(w, cmd.request)
            ? to_drive_units(config_.polarity[i] * v[i], config_.velocity_unit_radps)
            : 0;
    if (!core_.send_target(w, c, target)) ++failures;
  }
  if (!core_.end_cycle(now)) ++failures;
  return failures > 0 ? hal::Status::failed : status;
}

int CanopenWheelBase::send_quick_stop_all(hal::CanBus& bus, const MasterConfig& config) {
  int failed = 0;
  for (std::uint8_t node : config.node_ids) {
    if (bus.send(encode_rpdo1(node, {cw::kQuickStop, 0})) != hal::SendResult::sent) ++failed;
  }
  if (bus.send(encode_sync()) != hal::SendResult::sent) ++failed;
  return failed;
}

int CanopenWheelBase::send_nmt_stop_all(hal::CanBus& bus) {
  return bus.send(encode_nmt(NmtCommand::stop, 0)) == hal::SendResult::sent ? 0 : 1;
}

}  // namespace tandem::canopen
