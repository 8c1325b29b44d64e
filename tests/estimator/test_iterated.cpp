#include "estimator/iterated_predictor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "estimator/mlp_float.hpp"
#include "support/emulation.hpp"
#include "estimator/random_mlp.hpp"
#include "estimator/reference_model.hpp"
#include "estimator/scaler.hpp"

namespace tandem::est {
namespace {

constexpr double kRelTol = 1e-5;

struct Worst {
  double rel = 0.0;
  double abs = 0.0;
};

// |a - b| <= 1e-5 * |b| with a floor of 1e-5 * (the signal's own size) so that values that pass
// through zero are not held to an impossible relative bound.
void compare(const Prediction& a, const Prediction& b, int horizon, long tick, Worst& worst) {
  for (int h = 0; h < horizon; ++h)
    for (int c = 0; c < kChannels; ++c) {
      const double x = a[static_cast<std::size_t>(h)][static_cast<std::size_t>(c)];
      const double y = b[static_cast<std::size_t>(h)][static_cast<std::size_t>(c)];
      const double err = std::abs(x - y);
      worst.abs = std::max(worst.abs, err);
      worst.rel = std::max(worst.rel, err / std::max(std::abs(y), 1e-3));
      ASSERT_LE(err, kRelTol * std::max(std::abs(y), 0.1))
          << "tick " << tick << " step " << h << " channel " << c << ": " << x << " vs " << y;
    }
}

// Feeds both predictors the same stream of `ticks` consecutive ticks after the window is full
// and compares the rollouts every tick (every 10th under emulation, where a plain rollout
// costs ~70 ms; predict() does not change state, so drift in the carried sums still shows).
void expect_reuse_equals_plain(const MlpWeights& w, int ticks, int horizon, std::uint64_t seed) {
  const int every = tandem::testing::emulated() ? 10 : 1;
  auto reuse = std::make_unique<FloatIteratedPredictor>(w);
  auto plain = std::make_unique<FloatPlainPredictor>(w);
  auto a = std::make_unique<Prediction>();
  auto b = std::make_unique<Prediction>();
  Worst worst;
  int compared = 0;
  for (long t = 0, full = 0; full < ticks; ++t) {
    const Sample x = testing::table_signal(t, seed);
    reuse->push(x);
    plain->push(x);
    ASSERT_EQ(reuse->ready(), plain->ready());
    if (!reuse->ready()) continue;
    if (full++ % every != 0) continue;
    reuse->predict(horizon, *a);
    plain->predict(horizon, *b);
    compare(*a, *b, horizon, t, worst);
    if (::testing::Test::HasFatalFailure()) return;
    ++compared;
  }
  EXPECT_EQ(compared, (ticks + every - 1) / every);
  ::testing::Test::RecordProperty("worst_rel", std::to_string(worst.rel));
  std::printf("  reuse vs plain, %d consecutive ticks (%d compared), horizon %d: worst abs %.3g, "
              "worst rel %.3g\n", ticks, compared, horizon, worst.abs, worst.rel);
}

TEST(FloatIterated, ReuseEqualsPlainRandomReluWeights) {
  expect_reuse_equals_plain(testing::random_mlp(21, Activation::relu, std::sqrt(2.0)), 1200,
                            kHorizon, 3);
}

TEST(FloatIterated, ReuseEqualsPlainRandomTanhWeights) {
  expect_reuse_equals_plain(testing::random_mlp(22, Activation::tanh, 1.2), 1200, kHorizon, 4);
}

TEST(FloatIterated, ReuseEqualsPlainAtMaxHorizon) {
  expect_reuse_equals_plain(testing::random_mlp(23, Activation::tanh, 1.0), 1000, kMaxHorizon, 5);
}

// e1's reference models behave like a trained predictor (persistence plus a small learned
// correction), so the rollout stays in the range real inputs produce.
TEST(FloatIterated, ReuseEqualsPlainReferenceRelu) {
  expect_reuse_equals_plain(make_reference_weights({.seed = 3, .activation = Activation::relu}),
                            1000, kHorizon, 6);
}

TEST(FloatIterated, ReuseEqualsPlainReferenceTanhAtMaxHorizon) {
  expect_reuse_equals_plain(make_reference_weights({.seed = 4, .activation = Activation::tanh}),
                            1000, kMaxHorizon, 7);
}

// The float rollout against e1's independent double-precision one (reference_model.cpp), from
// SI input to SI output: catches a shared mistake in scaling or in the rollout order.
TEST(FloatIterated, RolloutMatchesDoubleReference) {
  for (const Activation act : {Activation::relu, Activation::tanh}) {
    const MlpWeights w = make_reference_weights({.seed = 8, .activation = act});
    auto reuse = std::make_unique<FloatIteratedPredictor>(w);
    std::deque<Sample> history;
    for (long t = 0; t < kWindow + 60; ++t) {
      const Sample x = testing::table_signal(t, 11);
      reuse->push(x);
      history.push_back(x);
      if (history.size() > static_cast<std::size_t>(kWindow)) history.pop_front();
    }
    std::vector<double> z;
    for (const Sample& x : history)
      for (int c = 0; c < kChannels; ++c)
        z.push_back((static_cast<double>(x[static_cast<std::size_t>(c)]) - static_cast<double>(w.scaler.mean[static_cast<std::size_t>(c)])) /
                    static_cast<double>(w.scaler.std[static_cast<std::size_t>(c)]));
    std::vector<double> z_ref(static_cast<std::size_t>(kMaxHorizon) * kChannels);
    rollout_reference(w, z.data(), kMaxHorizon, z_ref.data());
    auto out = std::make_unique<Prediction>();
    reuse->predict(kMaxHorizon, *out);
    double worst = 0.0;
    for (int h = 0; h < kMaxHorizon; ++h)
      for (int c = 0; c < kChannels; ++c) {
        const auto cs = static_cast<std::size_t>(c);
        const double ref = z_ref[static_cast<std::size_t>(h * kChannels + c)] * static_cast<double>(w.scaler.std[cs]) +
                           static_cast<double>(w.scaler.mean[cs]);
        const double got = static_cast<double>((*out)[static_cast<std::size_t>(h)][cs]);
        // Relative to the channel's spread: float rounding of 900-term sums, compounded over
        // up to 100 fed-back steps.
        const double err = std::abs(got - ref) / static_cast<double>(w.scaler.std[cs]);
        worst = std::max(worst, err);
        EXPECT_LT(err, 1e-4) << "activation " << static_cast<int>(act) << " step " << h << " channel " << c;
      }
    std::printf("  float vs double rollout (%s): worst error %.3g std\n",
                act == Activation::relu ? "relu" : "tanh", worst);
  }
}

// The paper's rollout written out with a deque of samples and the network called on a copy of
// the window: run, append the output, drop the oldest. Guards against both fast predictors
// sharing an indexing mistake.
TEST(FloatIterated, PlainIsThePapersRollout) {
  const MlpWeights w = testing::random_mlp(31, Activation::relu, std::sqrt(2.0));
  const MlpFloat mlp(w);
  auto plain = std::make_unique<FloatPlainPredictor>(w);
  auto reuse = std::make_unique<FloatIteratedPredictor>(w);
  std::deque<Sample> history;
  auto out = std::make_unique<Prediction>();
  auto out_reuse = std::make_unique<Prediction>();
  for (long t = 0; t < kWindow + 30; ++t) {
    const Sample x = testing::table_signal(t, 9);
    plain->push(x);
    reuse->push(x);
    history.push_back(normalize(w.scaler, x));
    if (history.size() > static_cast<std::size_t>(kWindow)) history.pop_front();
    if (t < kWindow - 1 || t % 10 != 0) continue;
    ASSERT_TRUE(plain->ready());
    plain->predict(kHorizon, *out);
    reuse->predict(kHorizon, *out_reuse);
    std::deque<Sample> win = history;
    for (int h = 0; h < kHorizon; ++h) {
      std::vector<float> in;
      for (const Sample& s : win) in.insert(in.end(), s.begin(), s.end());
      Sample z;
      mlp.forward(in.data(), z.data());
      const Sample expect = denormalize(w.scaler, z);
      const auto hs = static_cast<std::size_t>(h);
      for (std::size_t c = 0; c < static_cast<std::size_t>(kChannels); ++c) {
        ASSERT_FLOAT_EQ((*out)[hs][c], expect[c]) << "tick " << t << " step " << h;
        ASSERT_NEAR((*out_reuse)[hs][c], expect[c],
                    kRelTol * std::max(std::abs(static_cast<double>(expect[c])), 0.1));
      }
      win.push_back(z);
      win.pop_front();
    }
  }
}

TEST(FloatIterated, ReadyOnlyAfterAFullWindowAndAgainAfterReset) {
  const MlpWeights w = testing::random_mlp(41, Activation::tanh, 1.0);
  auto reuse = std::make_unique<FloatIteratedPredictor>(w);
  auto plain = std::make_unique<FloatPlainPredictor>(w);
  for (Predictor* p : {static_cast<Predictor*>(reuse.get()), static_cast<Predictor*>(plain.get())}) {
    for (int i = 0; i < kWindow - 1; ++i) p->push(testing::table_signal(i, 1));
    EXPECT_FALSE(p->ready()) << p->name();
    p->push(testing::table_signal(kWindow, 1));
    EXPECT_TRUE(p->ready()) << p->name();
    p->reset();
    EXPECT_FALSE(p->ready()) << p->name();
  }
}

// After reset the old history must leave no trace: a reset predictor and a fresh one fed the
// same samples predict the same.
TEST(FloatIterated, ResetForgetsHistory) {
  const MlpWeights w = testing::random_mlp(42, Activation::relu, std::sqrt(2.0));
  auto used = std::make_unique<FloatIteratedPredictor>(w);
  auto fresh = std::make_unique<FloatIteratedPredictor>(w);
  for (int i = 0; i < 400; ++i) used->push(testing::table_signal(i, 77));
  used->reset();
  for (int i = 0; i < kWindow; ++i) {
    used->push(testing::table_signal(1000 + i, 2));
    fresh->push(testing::table_signal(1000 + i, 2));
  }
  auto a = std::make_unique<Prediction>();
  auto b = std::make_unique<Prediction>();
  used->predict(kHorizon, *a);
  fresh->predict(kHorizon, *b);
  for (int h = 0; h < kHorizon; ++h)
    for (int c = 0; c < kChannels; ++c) EXPECT_EQ((*a)[static_cast<std::size_t>(h)][static_cast<std::size_t>(c)], (*b)[static_cast<std::size_t>(h)][static_cast<std::size_t>(c)]);
}

// predict() must not change the measured history: predicting twice gives the same answer and
// predicting or not between pushes gives the same later answer.
TEST(FloatIterated, PredictLeavesHistoryAlone) {
  const MlpWeights w = testing::random_mlp(43, Activation::tanh, 1.0);
  auto busy = std::make_unique<FloatIteratedPredictor>(w);
  auto quiet = std::make_unique<FloatIteratedPredictor>(w);
  auto a = std::make_unique<Prediction>();
  auto b = std::make_unique<Prediction>();
  for (int i = 0; i < kWindow + 20; ++i) {
    busy->push(testing::table_signal(i, 8));
    quiet->push(testing::table_signal(i, 8));
    if (busy->ready()) busy->predict(kMaxHorizon, *a);
  }
  busy->predict(kHorizon, *a);
  quiet->predict(kHorizon, *b);
  for (int h = 0; h < kHorizon; ++h)
    for (int c = 0; c < kChannels; ++c) EXPECT_EQ((*a)[static_cast<std::size_t>(h)][static_cast<std::size_t>(c)], (*b)[static_cast<std::size_t>(h)][static_cast<std::size_t>(c)]);
}

// A non-finite sample (a glitch upstream) poisons predictions while it is in the window, as
// it does for the plain rollout, but must not stick in the carried sums afterwards.
TEST(FloatIterated, RecoversOnceANonFiniteSampleLeavesTheWindow) {
  const MlpWeights w = testing::random_mlp(45, Activation::relu, std::sqrt(2.0));
  auto reuse = std::make_unique<FloatIteratedPredictor>(w);
  auto plain = std::make_unique<FloatPlainPredictor>(w);
  auto a = std::make_unique<Prediction>();
  auto b = std::make_unique<Prediction>();
  long t = 0;
  for (; t < kWindow + 10; ++t) {
    reuse->push(testing::table_signal(t, 6));
    plain->push(testing::table_signal(t, 6));
  }
  Sample bad = testing::table_signal(t++, 6);
  bad[1] = std::nanf("");
  reuse->push(bad);
  plain->push(bad);
  reuse->predict(kHorizon, *a);
  EXPECT_TRUE(std::isnan((*a)[0][0]));
  for (int i = 0; i < kWindow; ++i, ++t) {
    reuse->push(testing::table_signal(t, 6));
    plain->push(testing::table_signal(t, 6));
  }
  reuse->predict(kHorizon, *a);
  plain->predict(kHorizon, *b);
  Worst worst;
  compare(*a, *b, kHorizon, t, worst);
  EXPECT_TRUE(std::isfinite((*a)[kHorizon - 1][0]));
}

TEST(FloatIterated, RejectsBadScalerNamingTheField) {
  MlpWeights w = testing::random_mlp(44, Activation::relu, 1.0);
  w.scaler.std[2] = 0.0f;
  try {
    FloatIteratedPredictor p(w);
    FAIL() << "accepted std = 0";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("MlpWeights.scaler channel 2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tandem::est
