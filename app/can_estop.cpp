#include "app/can_estop.hpp"

namespace tandem::app {

int CanEmergencyStop::engage() {
  return canopen::CanopenWheelBase::send_quick_stop_all(bus_, config_) +
         canopen::CanopenWheelBase::send_nmt_stop_all(bus_);
}

}  // namespace tandem::app
