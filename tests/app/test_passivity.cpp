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

enum class Attack { wrong_sign, resonance, max_ahead };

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
    }
    for (int h = 0; h < horizon && h < est::kMaxHorizon; ++h) {
      est::Sample& row = out[static_cast<std::size_t>(h)];
      row.fill(0.0f);
      row[0] = static_cast<float>(vx + ox);
      row[1] = static_cast<float>(vy + oy);
      row[2] = last_[2];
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
            ctrl::ControlMode mode) {
  Config c = sim_config(task, kDurationPlan, mode);
  c.control.tank.enabled = tank_on;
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
  bool faults_without_tank = false;  // the attack that shows what the tank prevents
  // intent, or preview: the same attack through the plan over the whole horizon, which passes
  // every row of it (and the tank pays for what the plan sends).
  ctrl::ControlMode mode = ctrl::ControlMode::intent;
};

class Passivity : public ::testing::TestWithParam<Case> {};

TEST_P(Passivity, TheIntentTermDeliversNoMoreThanTheTankHoldsAndNothingFaults) {
  const Case& k = GetParam();
  const ctrl::EnergyTankConfig cfg = sim_config(k.task, 1.0).control.tank;
  const Outcome on = run(k.task, k.attack, k.frequency_hz, true, k.mode);
  EXPECT_EQ(on.faults, "");
  EXPECT_GT(on.intent_ticks, 1000u) << "the adversary must get through the trust checks";
  EXPECT_LE(on.tank.delivered_j, cfg.initial_j + cfg.harvest_fraction * on.tank.absorbed_j + 1e-9);
  EXPECT_LE(on.tank.delivered_j, on.tank.unlimited_j + 1e-9);
  if (!k.tank_decides) return;
  EXPECT_GT(on.tank.limited_ticks, 0u);
  // Without the tank the same attack delivers more than the bound allows (and more than with
  // it): the tank, not the trust checks, is what held it.
  const Outcome off = run(k.task, k.attack, k.frequency_hz, false, k.mode);
  EXPECT_GT(off.tank.delivered_j, cfg.initial_j + cfg.harvest_fraction * off.tank.absorbed_j);
  EXPECT_GT(off.tank.delivered_j, 2.0 * on.tank.delivered_j);
  if (k.faults_without_tank) {
    EXPECT_NE(off.faults, "") << "this attack faulted without the tank";
  }
}

// Preview (x86, J with / without the tank): lift_forward max_ahead 4.32 / 80.0, backward
// max_ahead 1.92 / 34.2. Its resonance cases are not here: backward 1 Hz (3.85 / 12.0 on x86)
// came out 4.9 / 9.6 under qemu-user aarch64, whose floating point takes another trajectory,
// inside the bound but under the 2x margin; open_short 0.5 Hz has 2.3x on x86.
// Measured (whole tasks, seed 1; J delivered with / without the tank): lift_forward max_ahead
// 4.83 / 82.1, and without the tank that run faults (gripper_displacement_limit); backward
// resonance 1 Hz 3.78 / 12.7, backward max_ahead 2.08 / 33.8, open_short resonance 0.5 Hz
// 4.58 / 10.4; 17 of the 72 attack runs over the 12 tasks need the tank to stay in the bound.
// The person's pull refills the tank faster than forward wrong_sign drains it (within the bound
// either way). rotate_ccw resonance 2 Hz faulted (base_accel_limit) until the controller's rate
// limit held in the world frame. Not here, open in issue 14: lift_lateral max_ahead faults
// (gripper_displacement_limit) with and without the tank, inside the energy bound: the tank
// bounds energy, not displacement.
INSTANTIATE_TEST_SUITE_P(Attacks, Passivity,
                         ::testing::Values(Case{"lift_forward", Attack::max_ahead, 0.0, true, true},
                                           Case{"backward", Attack::resonance, 1.0, true},
                                           Case{"backward", Attack::max_ahead, 0.0, true},
                                           Case{"open_short", Attack::resonance, 0.5, true},
                                           Case{"rotate_ccw", Attack::resonance, 2.0, false},
                                           Case{"forward", Attack::wrong_sign, 0.0, false},
                                           Case{"lift_forward", Attack::max_ahead, 0.0, true, true,
                                                ctrl::ControlMode::preview},
                                           Case{"backward", Attack::max_ahead, 0.0, true, false,
                                                ctrl::ControlMode::preview},
                                           Case{"rotate_ccw", Attack::resonance, 2.0, false, false,
                                                ctrl::ControlMode::preview}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           const char* a = i.param.attack == Attack::wrong_sign  ? "wrong_sign"
                                           : i.param.attack == Attack::resonance ? "resonance"
                                                                                 : "max_ahead";
                           return std::string(i.param.task) + "_" + a + "_" +
                                  std::to_string(static_cast<int>(10 * i.param.frequency_hz)) +
                                  (i.param.mode == ctrl::ControlMode::preview ? "_preview" : "");
                         });

}  // namespace
}  // namespace tandem::app
