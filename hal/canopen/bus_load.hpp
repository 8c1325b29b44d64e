#pragma once
// Bus load of a CANopen bus from the frames its configuration makes it carry: each cyclic
// stream (SYNC, every drive's RPDOs and TPDOs, heartbeats, a panel's event-timer TPDO) as a
// payload size and a rate. check-config reports it per bus and refuses a bus above
// kMaxBusLoadShare, the usual design margin: above ~70 % the lowest-priority frames (the
// heartbeats, the drives' high COB-IDs) start to wait whole periods behind the cyclic traffic.
//
// Frame length is the worst case of a classic CAN 2.0A data frame (11-bit identifier):
// 47 + 8 n bits plus the maximum stuff bits over the 34 + 8 n stuffed bits, floor((34+8n-1)/4)
// (Davis, Burns, Bril, Lukkien 2007, "Controller Area Network (CAN) schedulability analysis").
// Start-up SDO traffic is not cyclic and is left out; EMCY frames are events, also left out.
#include <array>
#include <cstdint>

#include "hal/canopen/joint_drive.hpp"
#include "hal/canopen/master.hpp"

namespace tandem::canopen {

inline constexpr double kMaxBusLoadShare = 0.70;

// Worst-case bits on the wire of one classic data frame with `payload_bytes` (0..8).
int worst_case_frame_bits(int payload_bytes);

struct FrameStream {
  const char* name = "";  // what it is, for the report ("RPDO1", "heartbeat", ...)
  int payload_bytes = 0;  // 0..8
  int count = 0;          // how many such frames per period (e.g. one per drive)
  double period_s = 0.0;  // > 0
};

// Up to this many distinct streams per bus (SYNC, 3 PDOs, 2 heartbeats, a panel's 2).
inline constexpr int kMaxStreams = 12;

struct BusLoad {
  std::array<FrameStream, kMaxStreams> streams{};
  int stream_count = 0;
  double frames_per_s = 0.0;
  double bits_per_s = 0.0;  // worst case, stuff bits included
  double share = 0.0;       // of bitrate_bps
  double bitrate_bps = 0.0;
};

// Adds one stream and updates the sums; false (nothing added) when the table is full, a payload
// is outside 0..8, the count is negative or the period is not finite and positive.
bool add_stream(BusLoad& load, const FrameStream& stream);

// The wheel bus as CanopenWheelBase drives it (its fixed PDO mapping, see master.hpp): SYNC
// and one RPDO1 (6 bytes), TPDO1 (6) and TPDO2 (4) per drive every sync period, the drives'
// heartbeats every drive_heartbeat_ms, the master's every master_heartbeat_ms; plus an operator
// panel when panel_period_s > 0 (TPDO1 of 1 byte and a heartbeat, each at that period).
BusLoad wheel_bus_load(const MasterConfig& config, double bitrate_bps, double panel_period_s);

// A bus of `drives` arm joints (joint_drive.hpp's mapping in `mode`), SYNC from the master
// every sync_period_ns, the joints' heartbeats every drive_heartbeat_ms and the master's every
// master_heartbeat_ms (0: not produced). Seven joints at 200 Hz fill half of a 1 Mbit/s bus,
// so two arms need a bus each.
BusLoad joint_bus_load(int drives, JointMode mode, std::int64_t sync_period_ns,
                       int drive_heartbeat_ms, int master_heartbeat_ms, double bitrate_bps);

}  // namespace tandem::canopen
