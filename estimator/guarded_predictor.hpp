#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "estimator/predictor.hpp"

namespace tandem::est {

// The runtime guard's parameters (config key model.guard). Plain data so the estimator does not
// depend on the app's config code; app/config.cpp parses and range-checks it, validate() below
// is the one place that knows what a usable set is.
struct GuardConfig {
  bool enabled = true;
  // Memory of the blend statistics and of the reported recent MSEs (exponential, per push).
  double time_constant_s = 2.0;
  // Excess over constant velocity's squared error the blend may run up before falling back:
  // the fallback fires when sum(guarded - (1 + margin) * const_vel) since the last time the
  // guard was no worse exceeds alarm_budget_s seconds of constant velocity's mean error.
  double margin = 0.03;
  double alarm_budget_s = 0.2;
  // The blend is used only while its recent record, each moment counted alike (squared errors
  // divided by their recent level), beats constant velocity's by this fraction. 0 since the
  // risk budget below bounds what a wrong bet can cost (0.05 before it: the synthetic study's
  // test dyads 0.9982x constant velocity with 0.05, 0.9962x with 0).
  double min_gain = 0.0;
  // Pure constant velocity in a speed regime (see kSpeedBins) until this much of the predictions
  // made in it have been scored since reset().
  double min_evidence_s = 1.0;
  // The risk budget: the output may deviate from constant velocity only as far as the worst
  // case of its unscored deviations is covered by what the output has earned against constant
  // velocity since reset() plus risk_allowance times constant velocity's scored squared error.
  // The worst case of a deviation u at a step whose constant-velocity error is unknown is
  // |u|^2 + 2 |u| E, with E = risk_sigmas times that error's recent RMS in the regime.
  // The output's squared error over steps 1..kHorizon then stays within (1 + risk_allowance) of
  // constant velocity's, summed since reset(), as long as constant velocity's errors keep to
  // risk_sigmas times their recent RMS in the direction of the deviation. The allowance is the
  // seed capital: a network that is never right costs at most risk_allowance times constant
  // velocity's error; what one earns is spent on larger deviations. The bound is on the sum since
  // reset(), not on a window: over a window, a network that earned a lot can spend it all, and
  // the gate and the CUSUM above are what answer that.
  double risk_allowance = 0.0005;
  double risk_sigmas = 2.0;
};
// "" when usable, else "<field>: expected ..., got ...".
std::string validate(const GuardConfig& c);

// What the guard is doing (telemetry, run summary). Recent values are the exponential means;
// run totals count from construction (reset() does not clear them).
struct GuardState {
  float mean_weight = 0;   // of the last predict(): 0 = constant velocity, 1 = the network
  bool fallback = false;   // the hard fallback is on (weights forced to 0; a closed gate shows as weight 0)
  // Recent mean squared velocity error per scored step, (m/s)^2, over h = 1..kHorizon.
  double recent_net_mse = 0, recent_const_vel_mse = 0, recent_guarded_mse = 0;
  // Run totals: sums of squared velocity error over every scored (prediction, step) pair.
  double total_net_se = 0, total_const_vel_se = 0, total_guarded_se = 0;
  std::uint64_t scored_steps = 0;
  std::uint64_t predictions = 0, fallback_predictions = 0;
  // Pure constant velocity (fallback, closed gate, no evidence yet, budget at 0).
  std::uint64_t held_predictions = 0;
  double weight_sum = 0;   // sum of mean_weight over predictions
  // The risk budget (GuardConfig::risk_allowance): the last prediction's scale on the blend's
  // deviation (1 = not limited), and the run's count of predictions it limited.
  float risk_scale = 1;
  std::uint64_t risk_limited_predictions = 0;
};

// Never lets the output be much worse than constant velocity (the newest sample held). Wraps a
// predictor (the network) and scores both online: each push x is the truth for step k of the
// prediction made k pushes ago (k = 1..kHorizon), so nothing is scored that the robot would not
// know by then. Per step h the blend is c + w_h (n_h - c), w_h in [0, 1] the least-squares
// optimum E[(y-c)(n-c)] / E[(n-c)^2] of the recent past, each push weighted by 1 / the recent
// error level so that a burst of fast motion does not rewrite w from its first instants, and
// kept per speed regime (kSpeedBins below: a walk's record says nothing about standing). Two
// switches put out pure constant velocity instead (the blend keeps being scored in the shadow):
// - the gate: the blend's recent record in the regime, also level-weighted, must beat constant
//   velocity's by min_gain (on the real recordings, where the network is 1.6-4x worse than constant
//   velocity, a blend that was right in the past still lost in the next burst; the gate keeps w = 0
//   unless the network has been useful for a while);
// - the hard fallback: a CUSUM of the blend's excess over (1 + margin) times constant velocity's
//   squared error (raw, the evaluation's metric) fires once the excess passes alarm_budget_s
//   seconds of constant velocity's mean error: the answer to a network that turns bad suddenly,
//   faster than any mean with a memory of the good past. It ends when the CUSUM is back at zero,
//   i.e. when the blend has earned back what it lost (the hysteresis).
// Neither can stop a bet that was already placed: the truth of step h arrives h pushes later,
// and on a short real recording one lost burst of predictions decides the whole score (cmu
// 131_01 lost 2.3 % in 0.15 s just after its gate opened). So a third layer scales every
// prediction's deviation from constant velocity by the largest s in [0, 1] whose worst case,
// added to that of the predictions still unscored, is covered by what the output has earned
// plus the allowance (GuardConfig::risk_allowance). A network that is never right costs at most
// the allowance; one that earns lets its deviations grow with what it earned.
// Acceleration rows are blended with the same w_h against constant velocity's zero
// acceleration, so they stay the derivative of the blended velocity. Steps past kHorizon (the
// evaluator asks for 100; the tick never does) use w of step kHorizon times the budget's scale,
// are not scored and not in the budget. A non-finite network row is passed on as it is
// (the safety monitor's invalid-prediction path owns that case) and is not scored.
// reset() forgets the window, the pending predictions and the statistics: a new stream starts
// at pure constant velocity again, like start-up (a reset means the history was broken, and the
// network's skill on the old stream says little about the new one).
// Memory is allocated in the constructor; push() and predict() neither allocate nor throw.
class GuardedPredictor final : public Predictor {
 public:
  // Precondition: inner != nullptr, validate(config) == "".
  GuardedPredictor(std::unique_ptr<Predictor> inner, const GuardConfig& config);
  const char* name() const override { return "guarded"; }
  void reset() override;
  void push(const Sample& x) override;
  bool ready() const override { return inner_->ready(); }
  void prefetch() const override { inner_->prefetch(); }
  void predict(int horizon, Prediction& out) override;

  const GuardState& state() const { return state_; }
  const Predictor& inner() const { return *inner_; }
  // The blend weight step h+1 would get now, in the regime of the newest sample (before any
  // fallback or closed gate), for tests.
  float weight(int h) const;

 private:
  // The network's skill depends on the motion regime (on the real recordings: good while a walk
  // goes on, bad when it starts or stops, bad at rest where constant velocity is exact), so the
  // weights and the gate keep their evidence per speed decade of the newest sample at the time
  // of prediction: below 1 cm/s, 1-10 cm/s, 0.1-1 m/s, above 1 m/s. A regime with no evidence
  // yet is pure constant velocity, as the whole stream is at start-up.
  static constexpr int kSpeedBins = 4;
  static int speed_bin(const Sample& x);
  struct Pending {
    std::uint64_t made_at = 0;  // push count when predicted; 0 = empty slot
    int rows = 0;
    int bin = 0;                                 // speed_bin() of the newest sample when predicted
    std::array<float, 3> held{};                 // constant velocity's prediction
    std::array<std::array<float, 3>, kHorizon> net{};
    std::array<float, kHorizon> w{};             // the blend's weight (before fallback)
    std::array<float, kHorizon> out_w{};         // the weight put out (gate, fallback, budget)
    std::array<double, kHorizon> risk{};         // worst case of the output's excess, per step
    double risk_left = 0;                        // of the steps not scored yet
  };
  struct Regime {
    std::array<double, kHorizon> cross{}, net_sq{};  // per step, decayed
    double blend_level = 0, held_level = 0;  // blend's and held's, divided by the recent level
    std::array<double, kHorizon> held_sq{}, count{};  // constant velocity's squared error, decayed
    std::uint64_t scored_items = 0;          // (prediction, step) pairs scored, not decayed
    bool gate = false;  // the blend's level-weighted record beats constant velocity by min_gain
  };
  struct Stats {
    std::array<Regime, kSpeedBins> regime{};
    // Per push sums of squared error (network, held, blend, output), pushes and items, decayed.
    double net = 0, held = 0, blend = 0, out = 0, pushes = 0, items = 0;
    double cusum = 0;
    // Since reset(), not decayed: the output's scored squared error below constant velocity's
    // (what it has earned, negative when it lost), and constant velocity's.
    double earned = 0, held_total = 0;
  };

  std::unique_ptr<Predictor> inner_;
  GuardConfig config_;
  double decay_;                 // per push
  double budget_pushes_;
  std::uint64_t min_evidence_items_;  // min_evidence_s of predictions, each scored kHorizon times
  std::unique_ptr<std::array<Pending, kHorizon>> pending_;
  Stats stats_;
  Sample last_{};
  std::uint64_t pushes_ = 0;
  bool fallback_ = false;
  GuardState state_;
};

}  // namespace tandem::est
