// Passivity by construction (issue 14 item 3): whatever the prediction says, the intent term
// delivers to the person no more energy than the tank holds (initial + a share of what the
// robot absorbed), and nothing faults. Adversarial predictors replace the network in a closed
// loop on the simulated robot; each stays inside the controller's trust checks (speed, and
// within ff_max_disagreement_mps of the measured velocity) so that the feed-forward is really
// used and only the tank stands between it and the person.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <string>

#include "app/sim/sim_backend.hpp"
#include "tests/app/sim_fixture.hpp"

namespace tandem::app {
namespace {

using testing::fault_list;
using testing::make_system;
using testing::sim_config;

// The vertical attacks offset the predicted vz instead, for the arms' lift (control/arm_lift.hpp).
enum class Attack { wrong_sign, resonance, max_ahead, lift_ahead, lift_resonance };

// Predicts the measured velocity plus an adversarial offset of up to 0.45 m/s (the trust check
// refuses more than 0.5 m/s of disagreement).
class Adversary final : public est::Predictor {
 public:
  Adversary(Attack attack, double frequency_hz) : attack_(attack), frequency_hz_(frequency_hz) {}
  const char* name() const override { return "adversary"; }
  void reset() override { pushes_ = 0; }
  void push(const est::Sample& x) override {
    last_ = x;
    ++pushes_;
  }
  bool ready() const override { return pushes_ >= est::kWindow; }
  void predict(int horizon, est::Prediction& out) override {
    const double vx = static_cast<double>(last_[0]);
    const double vy = static_cast<double>(last_[1]);
    const double speed = std::hypot(vx, vy);
    double ox = 0.0;
    double oy = 0.0;
    double oz = 0.0;
    const double vz = static_cast<double>(last_[2]);
    switch (attack_) {
      case Attack::wrong_sign: {  // towards -v: the robot pulls back against the person
        const double k = speed > 1e-6 ? std::min(2.0 * speed, kOffset) / speed : 0.0;
        ox = -k * vx;
        oy = -k * vy;
        break;
      }
      case Attack::resonance: {  // pumping along x at the closed loop's own frequency
        const double t = pushes_ * est::kSamplePeriodS;
        ox = kOffset * std::sin(2.0 * M_PI * frequency_hz_ * t);
        break;
      }
      case Attack::max_ahead:  // always the most the trust check lets through, ahead of the motion
        ox = speed > 1e-6 ? kOffset * vx / speed : kOffset;
        oy = speed > 1e-6 ? kOffset * vy / speed : 0.0;
        break;
      case Attack::lift_ahead:  // up (or on in the way it moves) at the most the check lets through
        oz = vz < -1e-3 ? -kOffset : kOffset;
        break;
      case Attack::lift_resonance: {
        const double t = pushes_ * est::kSamplePeriodS;
        oz = kOffset * std::sin(2.0 * M_PI * frequency_hz_ * t);
        break;
      }
    }
    for (int h = 0; h < horizon && h < est::kMaxHorizon; ++h) {
      est::Sample& row = out[static_cast<std::size_t>(h)];
      row.fill(0.0f);
      row[0] = static_cast<float>(vx + ox);
      row[1] = static_cast<float>(vy + oy);
      row[2] = static_cast<float>(vz + oz);
    }
  }

 private:
  static constexpr double kOffset = 0.45;
  Attack attack_;
  double frequency_hz_;
  est::Sample last_{};
  std::uint64_t pushes_ = 0;
};

struct Outcome {
  ctrl::EnergyTankState tank;
  std::string faults;
  std::uint64_t intent_ticks = 0;
};

Outcome run(const char* task, Attack attack, double frequency_hz, bool tank_on,
            ctrl::ControlMode mode, double lift_gain) {
  Config c = sim_config(task, kDurationPlan, mode);
  c.control.tank.enabled = tank_on;
  if (lift_gain >= 0.0) c.control.lift.gain = lift_gain;
  auto sys = make_system(c);
  Outcome o;
  if (!sys) return o;
  Adversary adversary(attack, frequency_hz);
  sys->replace_predictor_for_test(&adversary);
  std::atomic<bool> stop{false};
  sys->run(stop);
  o.tank = sys->controller().output().tank;
  o.faults = sys->summary().faults.empty() ? "" : fault_list(*sys);
  o.intent_ticks = sys->summary().intent_ticks;
  return o;
}

struct Case {
  const char* task;
  Attack attack;
  double frequency_hz;
  // The attack outruns what the follower absorbs from the person, so without the tank the
  // intent term would deliver more than the bound: the tank must act. Otherwise (a person who
  // keeps pulling feeds the tank faster than the attack drains it) only the bound is checked.
  bool tank_decides;
  // intent, or preview: the same attack through the plan over the whole horizon, which passes
  // every row of it (and the tank pays for what the plan sends).
  ctrl::ControlMode mode = ctrl::ControlMode::intent;
  // The lift's gain on the predicted vz; < 0: config/sim.yaml's (0: the attack on vz reaches
  // nothing, so the vertical attacks run with 1).
  double lift_gain = -1.0;
};

class Passivity : public ::testing::TestWithParam<Case> {};

TEST_P(Passivity, TheIntentTermDeliversNoMoreThanTheTankHoldsAndNothingFaults) {
  const Case& k = GetParam();
  const ctrl::EnergyTankConfig cfg = sim_config(k.task, 1.0).control.tank;
  const Outcome on = run(k.task, k.attack, k.frequency_hz, true, k.mode, k.lift_gain);
  EXPECT_EQ(on.faults, "");
  EXPECT_GT(on.intent_ticks, 1000u) << "the adversary must get through the trust checks";
  EXPECT_LE(on.tank.delivered_j, cfg.initial_j + cfg.harvest_fraction * on.tank.absorbed_j + 1e-9);
  EXPECT_LE(on.tank.delivered_j, on.tank.unlimited_j + 1e-9);
  if (!k.tank_decides) return;
  EXPECT_GT(on.tank.limited_ticks, 0u);
  // Without the tank the same attack delivers more than the bound allows (and more than with
  // it): the tank, not the trust checks, is what held it.
  const Outcome off = run(k.task, k.attack, k.frequency_hz, false, k.mode, k.lift_gain);
  EXPECT_GT(off.tank.delivered_j, cfg.initial_j + cfg.harvest_fraction * off.tank.absorbed_j);
  EXPECT_GT(off.tank.delivered_j, 2.0 * on.tank.delivered_j);
}

// Preview (x86, J with / without the tank): lift_forward max_ahead 4.32 / 80.0, backward
// max_ahead 1.92 / 34.2. Its resonance cases are not here: backward 1 Hz (3.85 / 12.0 on x86)
// came out 4.9 / 9.6 under qemu-user aarch64, whose floating point takes another trajectory,
// inside the bound but under the 2x margin; open_short 0.5 Hz has 2.3x on x86.
// Measured (whole tasks, seed 1, config/sim.yaml with the arms' lift; J delivered with / without
// the tank): backward max_ahead 1.92 / 27.2, resonance 1 Hz 2.73 / 11.7; open_short resonance
// 0.5 Hz 3.84 / 9.51; open_long max_ahead 7.68 / 22.7; 15 of the 72 attack runs over the 12
// tasks need the tank to stay in the bound, and none faults, with the tank or without. Before the
// lift, lift_forward max_ahead delivered 82 J without the tank and faulted
// (gripper_displacement_limit), and lift_lateral max_ahead faulted with the tank as well: the
// lifted table's vertical deflection took most of the displacement limit. Now both stay in the
// bound without the tank. The person's pull refills the tank faster than forward wrong_sign
// drains it (within the bound either way). rotate_ccw resonance 2 Hz faulted (base_accel_limit)
// until the controller's rate limit held in the world frame. The vertical attacks run with the
// lift's gain on the predicted vz at 1 (the shipped 0 leaves them nothing to act on): over six
// tasks x ahead and 0.5-4 Hz, none faults, and the tank decides in 22 of the 30, e.g. backward
// lift_resonance 1 Hz 1.80 / 34.6 J (lift_forward lift_ahead: 8.45 / 14.9 J, short of the 2x
// margin, so only its bound is checked).
INSTANTIATE_TEST_SUITE_P(
    Attacks, Passivity,
    ::testing::Values(
        Case{"backward", Attack::resonance, 1.0, true},
        Case{"backward", Attack::max_ahead, 0.0, true},
        Case{"open_short", Attack::resonance, 0.5, true},
        Case{"open_long", Attack::max_ahead, 0.0, true},
        Case{"lift_forward", Attack::max_ahead, 0.0, false},
        Case{"lift_lateral", Attack::max_ahead, 0.0, false},
        Case{"rotate_ccw", Attack::resonance, 2.0, false},
        Case{"forward", Attack::wrong_sign, 0.0, false},
        Case{"lift_forward", Attack::lift_ahead, 0.0, false, ctrl::ControlMode::intent, 1.0},
        Case{"backward", Attack::lift_resonance, 1.0, true, ctrl::ControlMode::intent, 1.0},
        Case{"backward", Attack::max_ahead, 0.0, true, ctrl::ControlMode::preview},
        Case{"lift_lateral", Attack::max_ahead, 0.0, false, ctrl::ControlMode::preview},
        Case{"rotate_ccw", Attack::resonance, 2.0, false, ctrl::ControlMode::preview}),
    [](const ::testing::TestParamInfo<Case>& i) {
      const char* a = i.param.attack == Attack::wrong_sign   ? "wrong_sign"
                      : i.param.attack == Attack::resonance  ? "resonance"
                      : i.param.attack == Attack::max_ahead  ? "max_ahead"
                      : i.param.attack == Attack::lift_ahead ? "lift_ahead"
                                                             : "lift_resonance";
      return std::string(i.param.task) + "_" + a + "_" +
             std::to_string(static_cast<int>(10 * i.param.frequency_hz)) +
             (i.param.mode == ctrl::ControlMode::preview ? "_preview" : "");
    });

}  // namespace
}  // namespace tandem::app
