#pragma once
// Passivity of the intent terms by construction: an energy tank on the port between the person
// (through the table) and the robot. The reactive follower is passive: it moves the base the way
// the table pulls, so the robot takes energy from the person, never gives it. A prediction-
// driven term can do the opposite (move ahead of, or against, the person and push the table),
// and a wrong or oscillating prediction could then pump energy into the coupled person-table-
// robot system. The tank bounds that: the intent terms may only deliver energy the tank holds,
// and the tank fills only from energy the robot has taken from the person (a fraction of it),
// up to a cap. So over any run, energy delivered by the intent terms <= initial_j +
// harvest_fraction x energy absorbed, whatever the prediction says (Franken et al. 2011; Ferraguti
// et al. 2015).
//
// Power is F . v with F the force the robot's grippers apply to the table and v the base
// velocity a term commands (planar, base frame), plus for the arms' lift (arm_lift.hpp) its
// prediction term's rate against the vertical force less the carried share: positive = the
// robot does work on the table.
// Allocation-free, never throws.
#include <cstdint>

namespace tandem::ctrl {

struct EnergyTankConfig {
  bool enabled = true;
  double initial_j = 1.0;  // what the tank holds at start-up and after reset()
  double max_j = 2.0;      // cap: a long passive stretch cannot bank a large burst
  // Share of the energy the robot absorbs from the person that refills the tank (< 1 keeps a
  // margin for what the accounting cannot see: rate limits, the drives' own lag).
  double harvest_fraction = 0.5;
};

// Returns nullptr when usable, else "field: expected ..." (a string literal).
const char* validate(const EnergyTankConfig& config);

struct EnergyTankState {
  double energy_j = 0;              // in the tank now
  double scale = 1;                 // factor applied to the intent term this tick (1 = untouched)
  double delivered_j = 0;           // energy the intent terms delivered since reset()
  double absorbed_j = 0;            // energy the robot took from the person since reset()
  double unlimited_j = 0;           // what the intent terms would have delivered without the tank
  std::uint64_t limited_ticks = 0;  // ticks the tank cut the intent term
};

class EnergyTank {
 public:
  explicit EnergyTank(const EnergyTankConfig& config);
  void reset();

  // One tick of length dt_s. `passive_power_w` is the power of the passive (follow) term,
  // `intent_power_w` that of the intent term as requested. Returns the factor in [0, 1] the
  // intent term is to be scaled by: 1 when the tank can pay for it (or it absorbs energy), less
  // when the tank would run dry. Non-finite powers give 0 (nothing is paid for blind). With the
  // tank disabled it returns 1 and only keeps the books.
  double step(double passive_power_w, double intent_power_w, double dt_s);

  const EnergyTankState& state() const { return state_; }

 private:
  EnergyTankConfig config_;
  EnergyTankState state_;
};

}  // namespace tandem::ctrl
