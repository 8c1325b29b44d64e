#pragma once
// Glue: one emulated CiA 402 drive on one SimCanBus endpoint, advanced by the SimClock. On each
// advance_to it feeds the drive every frame that arrived since the last call, each at its own
// arrival time (the drive is integrated up to that time first), then integrates to now.
#include <cstdint>

#include "hal/canopen/drive_emulator.hpp"
#include "hal/sim/sim_can_bus.hpp"
#include "hal/sim/sim_clock.hpp"

namespace tandem::sim {

class SimDriveNode final : public SimClock::Listener {
 public:
  // `endpoint` must outlive the node (it belongs to the SimCanBus).
  SimDriveNode(SimCanBus::Endpoint& endpoint, std::uint8_t node_id,
               const canopen::DriveParams& params = {})
      : endpoint_(endpoint), drive_(node_id, endpoint, params) {}

  void advance_to(std::int64_t now_ns) override;

  canopen::DriveEmulator& drive() { return drive_; }
  const canopen::DriveEmulator& drive() const { return drive_; }
  SimCanBus::Endpoint& endpoint() { return endpoint_; }

 private:
  SimCanBus::Endpoint& endpoint_;
  canopen::DriveEmulator drive_;
  std::int64_t last_ns_ = 0;
};

}  // namespace tandem::sim
