// Linked into every tests/app executable: they run the firmware with the simulated robot, as
// tandem-sim does, so its backends are registered before any test loads a config.
#include "app/sim/sim_backend.hpp"

namespace {
const bool kRegistered = (tandem::app::register_sim_backends(), true);
}  // namespace
