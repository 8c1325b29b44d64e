#pragma once
// The socketcan backend's simulated arms (arms.source: simulated), in tandem-sim only: the wheels
// on a real or virtual CAN bus, the arms sim::SimArms inside the firmware process holding the
// nominal grasp pose, nothing attached, optionally pushed by the config's hil_push block (as
// J^T F on each gripper) so that follow mode commands wheel motion. Bench tests of the wheel
// bus against drives or tandem-drive-sim, and the HIL's scenarios that do not put the arms on
// CAN. The production `tandem` refuses such a config (app/socketcan_backend.hpp).
#include <memory>

#include "app/socketcan_backend.hpp"

namespace tandem::app {

std::unique_ptr<SimulatedArms> make_socketcan_sim_arms(const Config& c, hal::Clock& clock);
// The socketcan backend with these arms: tandem-sim's entry (replaces the production one).
void register_socketcan_sim_backend();

}  // namespace tandem::app
