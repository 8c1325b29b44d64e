#include "app/arm_config.hpp"

#include <cstdio>

namespace tandem::app {
namespace {

constexpr const char* kSide[2] = {"left", "right"};
constexpr int kMasterNodeId = 0x7F;  // the master's heartbeat COB-ID 0x77F on every bus

}  // namespace

std::vector<ArmBus> arm_buses(const Config& c) {
  std::vector<ArmBus> buses;
  if (c.arms.source != ArmsSource::can) return buses;
  for (std::size_t a = 0; a < 2; ++a) {
    ArmBus* b = nullptr;
    for (ArmBus& x : buses) {
      if (x.interface == c.arms.bus[a].interface) b = &x;
    }
    if (b == nullptr) {
      buses.push_back(ArmBus{c.arms.bus[a].interface, {}, 0, {}});
      b = &buses.back();
    }
    b->arm[a] = true;
    b->drives += static_cast<int>(c.arms.bus[a].node_ids.size());
  }
  for (ArmBus& b : buses) {
    // Same timing as the wheel bus: one SYNC per loop period, the drives' heartbeats at
    // MasterConfig's drive_heartbeat_ms default (10 ms), the master's at can.master_heartbeat_ms.
    b.load = canopen::joint_bus_load(b.drives, c.arms.mode, c.loop.period_ns, 10,
                                     c.can.master_heartbeat_ms, c.arms.bitrate_kbps * 1e3);
  }
  return buses;
}

void validate_arms(const Config& c, std::vector<std::string>& errors) {
  const std::string& f = c.source;
  const ArmsConfig& a = c.arms;
  if (a.source != ArmsSource::can) return;
  if (c.backend != Backend::socketcan) {
    errors.push_back(f +
                     ": 'arms.source': expected simulated with backend sim (the simulation "
                     "brings its own arms), got can");
    return;
  }
  constexpr int kRates[] = {10, 20, 50, 125, 250, 500, 800, 1000};
  bool rate_ok = false;
  for (int r : kRates) rate_ok = rate_ok || r == a.bitrate_kbps;
  if (!rate_ok) {
    errors.push_back(f +
                     ": 'arms.bitrate_kbps': expected one of CiA 301's bit rates 10, 20, 50, "
                     "125, 250, 500, 800, 1000, got " +
                     std::to_string(a.bitrate_kbps));
  }
  for (std::size_t s = 0; s < 2; ++s) {
    const ArmBusConfig& b = a.bus[s];
    const std::string key = std::string("'arms.") + kSide[s];
    if (b.interface.empty()) {
      errors.push_back(f + ": " + key + ".interface': expected a CAN interface name, got \"\"");
    } else if (b.interface == c.can.interface) {
      errors.push_back(f + ": " + key + ".interface': expected another interface than the " +
                       "wheel bus (can.interface " + c.can.interface + "): each bus has one " +
                       "SYNC producer, got " + b.interface);
    }
    for (std::size_t j = 0; j < b.polarity.size(); ++j) {
      if (b.polarity[j] != 1.0 && b.polarity[j] != -1.0) {
        char got[32];
        std::snprintf(got, sizeof got, "%g", b.polarity[j]);
        errors.push_back(f + ": " + key + ".polarity': expected 1 or -1 per joint, got " + got +
                         " for joint " + std::to_string(j));
      }
    }
    for (int n : b.node_ids) {
      if (n == kMasterNodeId) {
        errors.push_back(f + ": " + key + ".node_ids': expected node ids other than 127 (the " +
                         "master's heartbeat id), got 127");
      }
    }
  }
  // Both arms on one interface: their node ids share it and must differ.
  if (a.bus[0].interface == a.bus[1].interface) {
    for (int n : a.bus[1].node_ids) {
      for (int m : a.bus[0].node_ids) {
        if (n == m) {
          errors.push_back(f + ": 'arms.right.node_ids': expected ids unused by arms.left on " +
                           "the shared interface " + a.bus[1].interface + ", got " +
                           std::to_string(n) + " twice");
        }
      }
    }
  }
  if (a.increments_per_rev * a.gear_ratio < 1000.0) {
    errors.push_back(f + ": 'arms.gear_ratio': expected increments_per_rev x gear_ratio >= 1000 " +
                     "increments per joint turn (coarser cannot hold a pose), got " +
                     std::to_string(a.increments_per_rev * a.gear_ratio));
  }
  if (!rate_ok) return;
  for (const ArmBus& b : arm_buses(c)) {
    if (b.load.share <= canopen::kMaxBusLoadShare) continue;
    char text[240];
    std::snprintf(text, sizeof text,
                  "expected an arm bus load <= %.0f %%, got %.1f %% on %s (%d joint drives, "
                  "%.0f frames/s, %.1f kbit/s worst case at loop.period_us %lld)",
                  canopen::kMaxBusLoadShare * 100, b.load.share * 100, b.interface.c_str(),
                  b.drives, b.load.frames_per_s, b.load.bits_per_s * 1e-3,
                  static_cast<long long>(c.loop.period_ns / 1000));
    errors.push_back(f + ": 'arms.bitrate_kbps': " + std::to_string(a.bitrate_kbps) +
                     " kbit/s: " + text);
  }
}

}  // namespace tandem::app
