#include "control/energy_tank.hpp"

#include <algorithm>
#include <cmath>

namespace tandem::ctrl {

// Field names as under control: in a config file (control.tank.*).
const char* validate(const EnergyTankConfig& c) {
  if (!(c.max_j > 0.0 && c.max_j <= 1000.0)) return "tank.max_j: expected a number in (0, 1000]";
  if (!(c.initial_j >= 0.0 && c.initial_j <= c.max_j))
    return "tank.initial_j: expected a number in [0, max_j]";
  if (!(c.harvest_fraction >= 0.0 && c.harvest_fraction <= 1.0))
    return "tank.harvest_fraction: expected a number in [0, 1]";
  return nullptr;
}

EnergyTank::EnergyTank(const EnergyTankConfig& config) : config_(config) {
  reset();
}

void EnergyTank::reset() {
  state_ = EnergyTankState{};
  state_.energy_j = config_.initial_j;
}

double EnergyTank::step(double passive_power_w, double intent_power_w, double dt_s) {
  EnergyTankState& s = state_;
  if (!std::isfinite(passive_power_w) || !std::isfinite(intent_power_w) || !(dt_s > 0.0)) {
    s.scale = config_.enabled ? 0.0 : 1.0;
    if (config_.enabled) ++s.limited_ticks;
    return s.scale;
  }
  const double want_j = std::max(intent_power_w, 0.0) * dt_s;
  s.unlimited_j += want_j;
  s.scale = 1.0;
  // Pay before harvesting: this tick's intake cannot fund this tick's output, so the books hold
  // at every tick, not only on average.
  if (config_.enabled && want_j > s.energy_j) {
    s.scale = s.energy_j / want_j;
    ++s.limited_ticks;
  }
  const double paid_j = s.scale * want_j;
  s.delivered_j += paid_j;
  const double absorbed_j =
      (std::max(-passive_power_w, 0.0) + s.scale * std::max(-intent_power_w, 0.0)) * dt_s;
  s.absorbed_j += absorbed_j;
  if (config_.enabled) {
    s.energy_j =
        std::clamp(s.energy_j - paid_j + config_.harvest_fraction * absorbed_j, 0.0, config_.max_j);
  }
  return s.scale;
}

}  // namespace tandem::ctrl
