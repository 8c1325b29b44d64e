#pragma once
#include "app/watchdog.hpp"
#include "hal/can_bus.hpp"
#include "hal/canopen/master.hpp"

namespace tandem::app {

// The watchdog's stop: engage() runs on the watchdog thread and sends quick-stop and NMT stop on
// a bus that thread may use while the loop is stuck. On SocketCAN that is the bus itself (send()
// is thread-safe). In simulation it is the sim bus's injection port (hal/sim/sim_can_bus.hpp),
// posting as the controller's endpoint; the bus takes the frames onto the wire on its own
// delivery path, so the loop's tick code never forwards them. In lockstep, simulated time is
// frozen while the loop stalls: the frames are on the bus at once and act as soon as simulated
// time moves again.
class CanEmergencyStop final : public EmergencyStop {
 public:
  CanEmergencyStop(hal::CanBus& bus, const canopen::MasterConfig& config)
      : bus_(bus), config_(config) {}
  int engage() override;

 private:
  hal::CanBus& bus_;  // used by the watchdog thread only (an injection port's only producer)
  canopen::MasterConfig config_;
};

}  // namespace tandem::app
