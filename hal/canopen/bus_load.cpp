#include "hal/canopen/bus_load.hpp"

#include <cmath>

namespace tandem::canopen {

int worst_case_frame_bits(int payload_bytes) {
  const int data_bits = 8 * payload_bytes;
  return 47 + data_bits + (34 + data_bits - 1) / 4;
}

bool add_stream(BusLoad& load, const FrameStream& s) {
  if (load.stream_count >= kMaxStreams || s.payload_bytes < 0 || s.payload_bytes > 8 ||
      s.count < 0 || !std::isfinite(s.period_s) || s.period_s <= 0.0) {
    return false;
  }
  load.streams[static_cast<std::size_t>(load.stream_count++)] = s;
  const double fps = s.count / s.period_s;
  load.frames_per_s += fps;
  load.bits_per_s += fps * worst_case_frame_bits(s.payload_bytes);
  load.share = load.bitrate_bps > 0.0 ? load.bits_per_s / load.bitrate_bps : 0.0;
  return true;
}

BusLoad wheel_bus_load(const MasterConfig& c, double bitrate_bps, double panel_period_s) {
  BusLoad load;
  load.bitrate_bps = bitrate_bps;
  const double sync_s = static_cast<double>(c.sync_period_ns) * 1e-9;
  const int drives = static_cast<int>(c.node_ids.size());
  add_stream(load, {"SYNC", 0, 1, sync_s});
  add_stream(load, {"RPDO1 controlword + target velocity", 6, drives, sync_s});
  add_stream(load, {"TPDO1 statusword + velocity actual", 6, drives, sync_s});
  add_stream(load, {"TPDO2 position actual", 4, drives, sync_s});
  if (c.drive_heartbeat_ms > 0) {
    add_stream(load, {"drive heartbeats", 1, drives, c.drive_heartbeat_ms * 1e-3});
  }
  if (c.master_heartbeat_ms > 0) {
    add_stream(load, {"master heartbeat", 1, 1, c.master_heartbeat_ms * 1e-3});
  }
  if (panel_period_s > 0.0) {
    add_stream(load, {"panel TPDO1", 1, 1, panel_period_s});
    add_stream(load, {"panel heartbeat", 1, 1, panel_period_s});
  }
  return load;
}

BusLoad joint_bus_load(int drives, JointMode mode, std::int64_t sync_period_ns,
                       int drive_heartbeat_ms, int master_heartbeat_ms, double bitrate_bps) {
  BusLoad load;
  load.bitrate_bps = bitrate_bps;
  const double sync_s = static_cast<double>(sync_period_ns) * 1e-9;
  add_stream(load, {"SYNC", 0, 1, sync_s});
  add_stream(load, {mode == JointMode::torque ? "RPDO1 controlword + target torque"
                                              : "RPDO1 controlword + target position",
                    joint_rpdo1_bytes(mode), drives, sync_s});
  add_stream(load, {"TPDO1 statusword + position actual", 6, drives, sync_s});
  add_stream(load, {"TPDO2 velocity + torque actual", 6, drives, sync_s});
  if (drive_heartbeat_ms > 0) {
    add_stream(load, {"joint heartbeats", 1, drives, drive_heartbeat_ms * 1e-3});
  }
  if (master_heartbeat_ms > 0) {
    add_stream(load, {"master heartbeat", 1, 1, master_heartbeat_ms * 1e-3});
  }
  return load;
}

}  // namespace tandem::canopen
