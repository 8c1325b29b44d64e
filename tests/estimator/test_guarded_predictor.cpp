// The runtime guard against adversarial and good inner predictors on a known signal: the guarded
// output is scored here independently of the guard's own bookkeeping, over sliding windows of
// predictions, against constant velocity (the newest sample held).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "estimator/baselines.hpp"
#include "estimator/guarded_predictor.hpp"

namespace tandem::est {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Walking-like team velocity: a few slow sinusoids per axis (0.15..1.3 Hz, up to ~0.8 m/s),
// acceleration channels their exact derivative.
Sample signal(long t) {
  const double s = static_cast<double>(t) * kSamplePeriodS;
  static constexpr double f[3][3] = {{0.15, 0.55, 1.3}, {0.21, 0.7, 1.1}, {0.3, 0.9, 1.25}};
  static constexpr double a[3][3] = {{0.5, 0.2, 0.08}, {0.3, 0.15, 0.06}, {0.05, 0.03, 0.02}};
  Sample x{};
  for (int c = 0; c < 3; ++c) {
    double v = 0, dv = 0;
    for (int i = 0; i < 3; ++i) {
      const double w = 2 * kPi * f[c][i];
      const double ph = 0.7 * (c + 1) + 1.9 * i;
      v += a[c][i] * std::sin(w * s + ph);
      dv += a[c][i] * w * std::cos(w * s + ph);
    }
    x[static_cast<std::size_t>(c)] = static_cast<float>(v);
    x[static_cast<std::size_t>(c + 3)] = static_cast<float>(dv);
  }
  return x;
}

// An inner predictor that knows the signal: `distort(t, h, truth, held)` turns the true future
// sample of step h (1-based) into its prediction.
using Distort = std::function<Sample(long t, int h, const Sample& truth, const Sample& held)>;
class Scripted final : public Predictor {
 public:
  explicit Scripted(Distort d) : distort_(std::move(d)) {}
  const char* name() const override { return "scripted"; }
  // Every test restarts its stream at sample 0 after a reset.
  void reset() override { count_ = t_ = 0; }
  void push(const Sample& x) override {
    held_ = x;
    ++count_;
    ++t_;
  }
  bool ready() const override { return count_ >= kWindow; }
  void predict(int horizon, Prediction& out) override {
    for (int h = 1; h <= horizon; ++h) out[static_cast<std::size_t>(h - 1)] = distort_(t_, h, signal(t_ + h - 1), held_);
  }

 private:
  Distort distort_;
  Sample held_{};
  long count_ = 0;
  long t_ = 0;  // index of the next sample the stream will deliver
};

Sample oracle(long, int, const Sample& truth, const Sample&) { return truth; }
Sample wrong_sign(long, int, const Sample& truth, const Sample& held) {
  Sample o = truth;
  for (std::size_t c = 0; c < 3; ++c) o[c] = 2 * held[c] - truth[c];
  return o;
}
Sample offset(long, int, const Sample& truth, const Sample&) {
  Sample o = truth;
  for (std::size_t c = 0; c < 3; ++c) o[c] += 0.15f;
  return o;
}
Distort noisy(double std_mps, std::uint64_t seed) {
  auto rng = std::make_shared<std::mt19937_64>(seed);
  return [rng, std_mps](long, int, const Sample& truth, const Sample&) {
    std::normal_distribution<double> n(0.0, std_mps);
    Sample o = truth;
    for (std::size_t c = 0; c < 3; ++c) o[c] += static_cast<float>(n(*rng));
    return o;
  };
}
// Good for `period` ticks, then wrong-signed for `period`, and so on.
Distort switching(long period) {
  return [period](long t, int h, const Sample& truth, const Sample& held) {
    return (t / period) % 2 == 0 ? oracle(t, h, truth, held) : wrong_sign(t, h, truth, held);
  };
}

struct Score {
  double worst_window_ratio = 0;  // guarded / const vel over the worst sliding window
  double total_ratio = 0;
  double net_ratio = 0;           // the inner predictor's own total / const vel
  double mean_weight = 0;         // the guard's own record: mean weight put out per prediction
  double own_ratio = 0;           // and its scored squared error / constant velocity's
};

// Streams `seconds` of the signal, predicting 50 steps after every push as the tick does, and
// scores steps 1..50 of every prediction; windows of `window_s` seconds of predictions, every
// 0.25 s.
Score run(Distort d, double seconds, double window_s, const GuardConfig& cfg = GuardConfig{}) {
  GuardedPredictor g(std::make_unique<Scripted>(d), cfg);
  Scripted net(d);
  ConstVelPredictor cv;
  const long n = std::lround(seconds / kSamplePeriodS);
  std::vector<double> se_g, se_c, se_n;
  std::vector<Sample> stream;
  for (long t = 0; t < n + kHorizon; ++t) stream.push_back(signal(t));
  Prediction pg{}, pc{}, pn{};
  for (long t = 0; t < n; ++t) {
    g.push(stream[static_cast<std::size_t>(t)]);
    net.push(stream[static_cast<std::size_t>(t)]);
    cv.push(stream[static_cast<std::size_t>(t)]);
    if (!g.ready()) continue;
    g.predict(kHorizon, pg);
    net.predict(kHorizon, pn);
    cv.predict(kHorizon, pc);
    double a = 0, b = 0, e = 0;
    for (std::size_t h = 0; h < static_cast<std::size_t>(kHorizon); ++h) {
      const Sample& y = stream[static_cast<std::size_t>(t + 1) + h];
      for (std::size_t c = 0; c < 3; ++c) {
        a += std::pow(static_cast<double>(pg[h][c] - y[c]), 2);
        b += std::pow(static_cast<double>(pc[h][c] - y[c]), 2);
        e += std::pow(static_cast<double>(pn[h][c] - y[c]), 2);
      }
    }
    se_g.push_back(a);
    se_c.push_back(b);
    se_n.push_back(e);
  }
  Score s;
  const auto w = static_cast<std::size_t>(std::lround(window_s / kSamplePeriodS));
  double tg = 0, tc = 0, tn = 0;
  for (std::size_t i = 0; i < se_g.size(); ++i) {
    tg += se_g[i];
    tc += se_c[i];
    tn += se_n[i];
  }
  s.total_ratio = tg / tc;
  s.net_ratio = tn / tc;
  const GuardState& st = g.state();
  s.mean_weight = st.weight_sum / static_cast<double>(st.predictions);
  s.own_ratio = st.total_guarded_se / st.total_const_vel_se;
  for (std::size_t start = 0; start + w <= se_g.size(); start += 50) {
    double a = 0, b = 0;
    for (std::size_t i = start; i < start + w; ++i) {
      a += se_g[i];
      b += se_c[i];
    }
    s.worst_window_ratio = std::max(s.worst_window_ratio, a / b);
  }
  std::printf("  guarded/const_vel: total %.4f, worst %.1f s window %.4f; inner/const_vel %.4f\n", s.total_ratio,
              window_s, s.worst_window_ratio, s.net_ratio);
  return s;
}

// The bound the guard promises for a network that is bad all along: never more than a few per
// cent worse than constant velocity over any 3 s.
constexpr double kWorstWindow = 1.05;

TEST(GuardedPredictor, WrongSignNetworkNeverCostsMoreThanAFewPercent) {
  const Score s = run(wrong_sign, 60, 3);
  EXPECT_GT(s.net_ratio, 3.0);  // the adversary is really bad
  EXPECT_LE(s.worst_window_ratio, kWorstWindow);
  EXPECT_LE(s.total_ratio, 1.01);
}

TEST(GuardedPredictor, ConstantOffsetNetworkNeverCostsMoreThanAFewPercent) {
  const Score s = run(offset, 60, 3);
  EXPECT_GT(s.net_ratio, 1.5);
  EXPECT_LE(s.worst_window_ratio, kWorstWindow);
}

TEST(GuardedPredictor, PureNoiseNetworkNeverCostsMoreThanAFewPercent) {
  const Score s = run(noisy(0.3, 7), 60, 3);
  EXPECT_GT(s.net_ratio, 3.0);
  EXPECT_LE(s.worst_window_ratio, kWorstWindow);
}

TEST(GuardedPredictor, OracleKeepsNearlyAllOfItsAdvantage) {
  const Score s = run(oracle, 60, 3);
  EXPECT_EQ(s.net_ratio, 0.0);
  // The first second is constant velocity by design (min_evidence_s), the next ~3 s the risk
  // budget's ramp (0.081 when written); after that w = 1.
  EXPECT_LE(s.total_ratio, 0.10);
  EXPECT_LE(s.worst_window_ratio, 1.0);
}

TEST(GuardedPredictor, NoisyButUsefulNetworkKeepsMostOfItsAdvantage) {
  const Score s = run(noisy(0.05, 3), 60, 3);
  ASSERT_LT(s.net_ratio, 0.6);
  EXPECT_LE(s.total_ratio, s.net_ratio + 0.05);
  EXPECT_LE(s.worst_window_ratio, 1.0);
}

// A network that turns bad without warning every 4 s: the loss before the fallback fires is
// bounded by the alarm budget plus the predictions already made (up to 50 steps each), not by
// the time constant; that sunk part is why the bound here is 1.35 and not 1.05. (Measured before
// the gate and the level weighting: 1.10-1.40 for time constants 0.5-4 s and budgets 0.01-0.2 s;
// 0.05 s gave 1.23 but fell back on 26 % of a simulated walk where the network is 2x better than
// constant velocity, 0.2 s on 0-3 %. The shipped set: 1.343.)
TEST(GuardedPredictor, NetworkThatTurnsBadIsCaughtQuickly) {
  const Score s = run(switching(800), 64, 3);
  EXPECT_LT(s.total_ratio, 0.92);  // it still gains in the good phases (0.9005 when written)
  EXPECT_LE(s.worst_window_ratio, 1.35);
}

// Pushes x into both and, once the guard is ready, predicts 50 steps with both: the index
// (step * 6 + channel) of the first value where the guard is not constant velocity bit for bit,
// else -1.
int first_difference_from_const_vel(GuardedPredictor& g, ConstVelPredictor& cv, const Sample& x) {
  g.push(x);
  cv.push(x);
  if (!g.ready()) return -1;
  Prediction pg{}, pc{};
  g.predict(kHorizon, pg);
  cv.predict(kHorizon, pc);
  for (std::size_t h = 0; h < static_cast<std::size_t>(kHorizon); ++h)
    for (std::size_t c = 0; c < 6; ++c)
      if (pg[h][c] != pc[h][c]) return static_cast<int>(h * 6 + c);
  return -1;
}

// The lost bet the gate and the fallback cannot prevent: a network that was barely useful (a
// small true signal in much noise, so the blend's weight is small but positive and its record
// beats constant velocity) and then, without warning, predicts the opposite of the truth, five
// times over. The weights take their time constant to follow, the CUSUM is off here, and every
// prediction already made is lost when the truth arrives. Only the risk budget bounds the cost:
// the output's squared error stays within (1 + risk_allowance) of constant velocity's, while
// the same guard without a budget (allowance 1) loses far more.
Distort treacherous(long period, std::uint64_t seed) {
  auto rng = std::make_shared<std::mt19937_64>(seed);
  return [rng, period](long t, int, const Sample& truth, const Sample& held) {
    std::normal_distribution<double> n(0.0, 0.3);
    Sample o = truth;
    const bool good = (t / period) % 2 == 0;
    for (std::size_t c = 0; c < 3; ++c)
      o[c] = good ? truth[c] + static_cast<float>(n(*rng)) : held[c] - 5.0f * (truth[c] - held[c]);
    return o;
  };
}
GuardConfig budget_only(double allowance) {
  GuardConfig c;
  c.margin = 1.0;
  c.alarm_budget_s = 10.0;
  c.min_gain = 0.0;
  c.risk_allowance = allowance;
  return c;
}

TEST(GuardedPredictor, RiskBudgetBoundsTheLossOfABetThatTurnsBad) {
  const GuardConfig cfg = budget_only(GuardConfig{}.risk_allowance);
  const Score unbounded = run(treacherous(1200, 5), 60, 3, budget_only(1.0));
  // The adversary really does cost an unbudgeted blend: 1.022 when written, 44x the allowance.
  EXPECT_GT(unbounded.total_ratio, 1.01);
  const Score s = run(treacherous(1200, 5), 60, 3, cfg);
  EXPECT_LE(s.total_ratio, 1.0 + cfg.risk_allowance);  // 1.0000 when written
  EXPECT_LE(s.own_ratio, 1.0 + cfg.risk_allowance);    // the guard's own books agree
  std::printf("  mean weight: %.4f budgeted, %.4f without\n", s.mean_weight, unbounded.mean_weight);
  // And it did bet (0.0035 against the unbudgeted 0.0117 when written): a guard that never
  // deviates from constant velocity would pass the bounds above and prove nothing.
  EXPECT_GT(s.mean_weight, 0.1 * unbounded.mean_weight);
}

// No capital, no bet: with risk_allowance 0 the output is constant velocity bit for bit whatever
// the network, and with risk_sigmas 0 as well (a worst case of |u|^2 alone, and a budget that
// is exactly 0) nothing becomes NaN.
TEST(GuardedPredictor, NoAllowanceMeansConstantVelocityBitForBit) {
  for (const double sigmas : {2.0, 0.0}) {
    GuardConfig cfg = budget_only(0.0);
    cfg.risk_sigmas = sigmas;
    GuardedPredictor g(std::make_unique<Scripted>(oracle), cfg);
    ConstVelPredictor cv;
    for (long t = 0; t < 3000; ++t)
      ASSERT_EQ(first_difference_from_const_vel(g, cv, signal(t)), -1)
          << "sigmas " << sigmas << " t " << t;
    EXPECT_GT(g.weight(49), 0.99f);  // the blend would have used the oracle
    EXPECT_EQ(g.state().risk_scale, 0.0f);
    EXPECT_GT(g.state().risk_limited_predictions, 0u);
  }
}

// Stop and go: 6 s of the walking signal, then 3 s standing exactly still, repeated. The inner
// predictor knows the future while the team moves and creeps at 5 cm/s while it stands, as the
// network did on the hand-guided recordings (panda-comanip r3: 1.013x constant velocity when
// one set of weights served both). The weights are kept per speed regime, so the record of the
// walk never vouches for the creep: every prediction made standing is constant velocity, bit
// for bit, and the walk keeps its gain.
Sample stop_and_go(long t) {
  return t % 1800 < 1200 ? signal(t) : Sample{};
}
class CreepsAtRest final : public Predictor {
 public:
  const char* name() const override { return "creeps_at_rest"; }
  void reset() override { t_ = 0; }
  void push(const Sample& x) override {
    held_ = x;
    ++t_;
  }
  bool ready() const override { return t_ >= kWindow; }
  void predict(int horizon, Prediction& out) override {
    const bool still = held_[0] == 0.0f && held_[1] == 0.0f && held_[2] == 0.0f;
    for (int h = 1; h <= horizon; ++h) {
      Sample o = still ? held_ : stop_and_go(t_ + h - 1);
      if (still) o[0] += 0.05f;
      out[static_cast<std::size_t>(h - 1)] = o;
    }
  }

 private:
  Sample held_{};
  long t_ = 0;
};

TEST(GuardedPredictor, WeightsLearntWhileMovingAreNotUsedStandingStill) {
  GuardedPredictor g(std::make_unique<CreepsAtRest>(), GuardConfig{});
  Prediction out{};
  double moving_se = 0, moving_cv_se = 0;
  long still_predictions = 0;
  for (long t = 0; t < 5 * 1800; ++t) {
    const Sample x = stop_and_go(t);
    g.push(x);
    if (!g.ready()) continue;
    g.predict(kHorizon, out);
    if (x[0] == 0.0f && x[1] == 0.0f && x[2] == 0.0f) {
      ++still_predictions;
      for (std::size_t h = 0; h < static_cast<std::size_t>(kHorizon); ++h)
        for (std::size_t c = 0; c < 6; ++c)
          ASSERT_EQ(out[h][c], 0.0f) << "t " << t << " step " << h + 1;
      continue;
    }
    if (t % 1800 >= 1200 - kHorizon) continue;  // the stop itself is scored by neither regime alone
    for (std::size_t h = 0; h < static_cast<std::size_t>(kHorizon); ++h) {
      const Sample y = stop_and_go(t + 1 + static_cast<long>(h));
      for (std::size_t c = 0; c < 3; ++c) {
        moving_se += std::pow(static_cast<double>(out[h][c] - y[c]), 2);
        moving_cv_se += std::pow(static_cast<double>(x[c] - y[c]), 2);
      }
    }
  }
  EXPECT_GT(still_predictions, 2500);
  EXPECT_LT(moving_se, 0.2 * moving_cv_se);
}

TEST(GuardedPredictor, FallbackFlagAndStateAreReported) {
  GuardedPredictor g(std::make_unique<Scripted>(wrong_sign), GuardConfig{});
  Prediction out{};
  for (long t = 0; t < 3000; ++t) {
    g.push(signal(t));
    if (g.ready()) g.predict(kHorizon, out);
  }
  const GuardState& s = g.state();
  EXPECT_GT(s.recent_net_mse, 3.0 * s.recent_const_vel_mse);
  EXPECT_LE(s.recent_guarded_mse, 1.03 * s.recent_const_vel_mse);
  EXPECT_LE(s.total_guarded_se, 1.03 * s.total_const_vel_se);
  EXPECT_EQ(s.predictions, 3000u - kWindow + 1);
  EXPECT_GT(s.scored_steps, 0u);
  EXPECT_LT(s.weight_sum / static_cast<double>(s.predictions), 0.01);
  EXPECT_GE(s.held_predictions, s.fallback_predictions);
  EXPECT_GT(s.held_predictions, s.predictions * 9 / 10);
}

TEST(GuardedPredictor, StartsAsConstantVelocityAndAfterResetAgain) {
  GuardConfig cfg;
  GuardedPredictor g(std::make_unique<Scripted>(oracle), cfg);
  ConstVelPredictor cv;
  Prediction pg{};
  const long evidence = std::lround(cfg.min_evidence_s / kSamplePeriodS);
  for (int round = 0; round < 2; ++round) {
    long t = 0;
    for (; t < kWindow + evidence - 1; ++t)  // scoring starts one push after the first prediction
      ASSERT_EQ(first_difference_from_const_vel(g, cv, signal(t)), -1)
          << "round " << round << " t " << t;
    // Then the risk budget lets the deviation grow as fast as the oracle earns it.
    const long start = t;
    for (; t < start + 2000 && !(g.state().mean_weight > 0.99f); ++t) {
      g.push(signal(t));
      g.predict(kHorizon, pg);
    }
    std::printf("  weight > 0.99 after %ld pushes of evidence\n", t - start);
    EXPECT_GT(g.state().mean_weight, 0.99f);
    EXPECT_LT(t - start, 800);  // 650 pushes (3.3 s) when written
    g.reset();
    cv.reset();
    EXPECT_FALSE(g.ready());
    EXPECT_EQ(g.state().recent_net_mse, 0.0);
    EXPECT_EQ(g.weight(10), 0.0f);
  }
}

TEST(GuardedPredictor, DeterministicAndResetEqualsFresh) {
  auto stream = [](GuardedPredictor& g, std::vector<float>& trace) {
    Prediction out{};
    for (long t = 0; t < 2000; ++t) {
      g.push(signal(t));
      if (!g.ready()) continue;
      g.predict(t % 10 == 0 ? kMaxHorizon : kHorizon, out);
      trace.push_back(out[9][0]);
      trace.push_back(out[49][1]);
      trace.push_back(out[49][4]);
    }
  };
  GuardedPredictor a(std::make_unique<Scripted>(noisy(0.05, 11)), GuardConfig{});
  GuardedPredictor b(std::make_unique<Scripted>(noisy(0.05, 11)), GuardConfig{});
  std::vector<float> ta, tb, tc;
  stream(a, ta);
  stream(b, tb);
  ASSERT_EQ(ta.size(), tb.size());
  EXPECT_EQ(std::memcmp(ta.data(), tb.data(), ta.size() * sizeof(float)), 0);
  // A guard that was reset behaves as one that never saw anything.
  GuardedPredictor c(std::make_unique<Scripted>(oracle), GuardConfig{});
  GuardedPredictor d(std::make_unique<Scripted>(oracle), GuardConfig{});
  std::vector<float> warm, after_reset, fresh;
  stream(c, warm);
  c.reset();
  stream(c, after_reset);
  stream(d, fresh);
  ASSERT_EQ(after_reset.size(), fresh.size());
  EXPECT_EQ(std::memcmp(after_reset.data(), fresh.data(), fresh.size() * sizeof(float)), 0);
}

TEST(GuardedPredictor, NonFiniteNetworkRowsPassThroughAndDoNotPoisonTheScores) {
  Distort sometimes_nan = [](long t, int h, const Sample& truth, const Sample& held) {
    Sample o = oracle(t, h, truth, held);
    if (t % 100 == 0 && h == 5) o[1] = std::numeric_limits<float>::quiet_NaN();
    return o;
  };
  GuardedPredictor g(std::make_unique<Scripted>(sometimes_nan), GuardConfig{});
  Prediction out{};
  int nan_rows = 0;
  for (long t = 0; t < 2000; ++t) {
    g.push(signal(t));
    if (!g.ready()) continue;
    g.predict(kHorizon, out);
    nan_rows += std::isnan(out[4][1]) ? 1 : 0;
  }
  EXPECT_GT(nan_rows, 0);
  EXPECT_TRUE(std::isfinite(g.state().recent_guarded_mse));
  EXPECT_GT(g.weight(4), 0.99f);
}

TEST(GuardConfig, ValidateNamesTheField) {
  EXPECT_EQ(validate(GuardConfig{}), "");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const struct {
    const char* field;
    double GuardConfig::*member;
    double bad;
  } cases[] = {{"time_constant_s", &GuardConfig::time_constant_s, 0.0},
               {"margin", &GuardConfig::margin, -0.1},
               {"alarm_budget_s", &GuardConfig::alarm_budget_s, nan},
               {"min_gain", &GuardConfig::min_gain, 1.5},
               {"min_evidence_s", &GuardConfig::min_evidence_s, 1e9},
               {"risk_allowance", &GuardConfig::risk_allowance, -0.1},
               {"risk_sigmas", &GuardConfig::risk_sigmas, nan}};
  for (const auto& k : cases) {
    GuardConfig c;
    c.*k.member = k.bad;
    EXPECT_EQ(validate(c).rfind(std::string(k.field) + ":", 0), 0u) << validate(c);
  }
}

}  // namespace
}  // namespace tandem::est
