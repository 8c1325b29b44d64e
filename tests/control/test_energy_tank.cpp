// The energy tank on its own: it pays for the intent term only from what it holds, refills from
// absorbed energy at harvest_fraction up to max_j, and its books hold at every tick.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "control/energy_tank.hpp"

namespace tandem::ctrl {
namespace {

constexpr double kDt = 0.005;

EnergyTankConfig config(double initial_j, double max_j, double harvest) {
  EnergyTankConfig c;
  c.initial_j = initial_j;
  c.max_j = max_j;
  c.harvest_fraction = harvest;
  return c;
}

TEST(EnergyTank, PaysFromWhatItHoldsThenCutsToWhatIsLeft) {
  EnergyTank tank(config(1.0, 2.0, 0.5));
  // 100 W for 5 ms = 0.5 J per tick: two ticks paid in full, then nothing is left.
  EXPECT_DOUBLE_EQ(tank.step(0.0, 100.0, kDt), 1.0);
  EXPECT_DOUBLE_EQ(tank.step(0.0, 100.0, kDt), 1.0);
  EXPECT_NEAR(tank.state().energy_j, 0.0, 1e-12);
  EXPECT_NEAR(tank.step(0.0, 100.0, kDt), 0.0, 1e-12);
  EXPECT_NEAR(tank.state().delivered_j, 1.0, 1e-12);
  EXPECT_NEAR(tank.state().unlimited_j, 1.5, 1e-12);
  EXPECT_EQ(tank.state().limited_ticks, 1u);
}

TEST(EnergyTank, PartialPaymentScalesTheTerm) {
  EnergyTank tank(config(0.25, 2.0, 0.5));
  EXPECT_NEAR(tank.step(0.0, 100.0, kDt), 0.5, 1e-12);  // 0.25 J of the 0.5 J asked
  EXPECT_NEAR(tank.state().energy_j, 0.0, 1e-12);
}

TEST(EnergyTank, RefillsFromAbsorbedEnergyAtTheHarvestFractionUpToTheCap) {
  EnergyTank tank(config(0.0, 2.0, 0.5));
  // The follower absorbs 40 W (its power is negative): 0.2 J per tick, 0.1 J of it kept.
  for (int i = 0; i < 10; ++i) tank.step(-40.0, 0.0, kDt);
  EXPECT_NEAR(tank.state().energy_j, 1.0, 1e-12);
  EXPECT_NEAR(tank.state().absorbed_j, 2.0, 1e-12);
  for (int i = 0; i < 100; ++i) tank.step(-40.0, 0.0, kDt);
  EXPECT_DOUBLE_EQ(tank.state().energy_j, 2.0);
  // An intent term that absorbs energy (negative power) is never cut and refills as well.
  EnergyTank t2(config(0.0, 2.0, 1.0));
  EXPECT_DOUBLE_EQ(t2.step(0.0, -20.0, kDt), 1.0);
  EXPECT_NEAR(t2.state().energy_j, 0.1, 1e-12);
}

TEST(EnergyTank, ThisTicksIntakeDoesNotFundThisTicksOutput) {
  EnergyTank tank(config(0.0, 2.0, 1.0));
  // Empty tank: the term is cut although the follower absorbs more than it asks this tick.
  EXPECT_DOUBLE_EQ(tank.step(-100.0, 50.0, kDt), 0.0);
  EXPECT_DOUBLE_EQ(tank.step(-100.0, 50.0, kDt), 1.0);  // paid from the last tick's intake
}

TEST(EnergyTank, BooksHoldUnderAnAdversarialPowerSequence) {
  const EnergyTankConfig c = config(1.0, 2.0, 0.5);
  EnergyTank tank(c);
  for (int i = 0; i < 20000; ++i) {
    const double t = i * kDt;
    const double passive = -30.0 * (1.0 + std::sin(0.7 * t));      // always absorbing
    const double intent = 200.0 * std::sin(2.0 * M_PI * 1.3 * t);  // pumping at 1.3 Hz
    tank.step(passive, intent, kDt);
    const EnergyTankState& s = tank.state();
    ASSERT_GE(s.energy_j, 0.0);
    ASSERT_LE(s.energy_j, c.max_j);
    ASSERT_LE(s.delivered_j, c.initial_j + c.harvest_fraction * s.absorbed_j + 1e-9)
        << "tick " << i;
  }
  // The adversary asked for far more than the bound: the tank is what kept it there.
  const EnergyTankState& s = tank.state();
  EXPECT_GT(s.unlimited_j, c.initial_j + c.harvest_fraction * s.absorbed_j);
  EXPECT_GT(s.limited_ticks, 100u);
}

TEST(EnergyTank, NonFinitePowerPaysNothing) {
  EnergyTank tank(config(1.0, 2.0, 0.5));
  EXPECT_EQ(tank.step(0.0, std::numeric_limits<double>::quiet_NaN(), kDt), 0.0);
  EXPECT_EQ(tank.step(std::numeric_limits<double>::infinity(), 1.0, kDt), 0.0);
  EXPECT_DOUBLE_EQ(tank.state().energy_j, 1.0);
}

TEST(EnergyTank, DisabledKeepsTheBooksAndNeverCuts) {
  EnergyTankConfig c = config(1.0, 2.0, 0.5);
  c.enabled = false;
  EnergyTank tank(c);
  for (int i = 0; i < 10; ++i) EXPECT_DOUBLE_EQ(tank.step(0.0, 100.0, kDt), 1.0);
  EXPECT_NEAR(tank.state().delivered_j, 5.0, 1e-12);
  EXPECT_EQ(tank.state().limited_ticks, 0u);
}

TEST(EnergyTank, ResetRestoresTheInitialEnergyAndClearsTheBooks) {
  EnergyTank tank(config(1.0, 2.0, 0.5));
  tank.step(0.0, 100.0, kDt);
  tank.reset();
  EXPECT_DOUBLE_EQ(tank.state().energy_j, 1.0);
  EXPECT_DOUBLE_EQ(tank.state().delivered_j, 0.0);
}

TEST(EnergyTank, ValidateNamesTheField) {
  EXPECT_EQ(validate(config(1.0, 2.0, 0.5)), nullptr);
  EXPECT_STREQ(validate(config(3.0, 2.0, 0.5)), "tank.initial_j: expected a number in [0, max_j]");
  EXPECT_STREQ(validate(config(0.0, 0.0, 0.5)), "tank.max_j: expected a number in (0, 1000]");
  EXPECT_STREQ(validate(config(1.0, 2.0, 1.5)),
               "tank.harvest_fraction: expected a number in [0, 1]");
}

}  // namespace
}  // namespace tandem::ctrl
