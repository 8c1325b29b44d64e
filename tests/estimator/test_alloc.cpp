// Real-time proof: after start-up, predictor ticks (push + predict) make no heap allocation.
// The counting allocator (tests/support/alloc_counter.hpp) sees operator new and malloc.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>

#include "estimator/baselines.hpp"
#include "estimator/denormals.hpp"
#include "estimator/guarded_predictor.hpp"
#include "estimator/iterated_predictor.hpp"
#include "estimator/kalman.hpp"
#include "estimator/mlp_fixed.hpp"
#include "estimator/random_mlp.hpp"
#include "estimator/reference_model.hpp"
#include "support/alloc_counter.hpp"
#include "support/emulation.hpp"

namespace tandem::est {
namespace {

// Keeps the compiler from eliding an allocation in the self-tests.
void* volatile g_sink = nullptr;

using tandem::testing::CountAllocations;

TEST(AllocCounter, SeesOperatorNew) {
  long n = 0;
  {
    CountAllocations c;
    g_sink = new int(5);
    n = c.count();
  }
  delete static_cast<int*>(g_sink);
  EXPECT_GE(n, 1);
}

TEST(AllocCounter, SeesMallocWhereItCanBeReplaced) {
  if (!TANDEM_COUNTS_MALLOC) GTEST_SKIP() << "malloc belongs to the sanitizer runtime here";
  long n = 0;
  {
    CountAllocations c;
    g_sink = std::malloc(64);
    n = c.count();
  }
  std::free(g_sink);
  EXPECT_GE(n, 1);
}

// Start-up (construction, first full window, one prediction at each horizon) happens outside
// the counted region; then 10,000 ticks of push + predict, mostly at the controller's horizon
// and every tenth at the evaluation's. Float-MLP rollouts take ~25-70 ms each under qemu, and
// a plain rollout costs ~50 ms under ASan (where malloc is not counted anyway, only operator
// new), so those runs do fewer ticks (the code path per tick is the same every tick); the
// native release run does all 10,000.
void expect_no_allocation(Predictor& p, bool heavy) {
#if defined(__SANITIZE_ADDRESS__)
  const int ticks = heavy ? 1000 : 10000;
  if (heavy) std::printf("  sanitizer build: 1000 ticks instead of 10000\n");
#else
  const int ticks = heavy ? tandem::testing::scaled(10000, 300, "ticks") : 10000;
#endif
  flush_denormals();
  auto out = std::make_unique<Prediction>();
  long t = 0;
  for (; t < kWindow; ++t) p.push(testing::table_signal(t, 3));
  p.predict(kHorizon, *out);
  p.predict(kMaxHorizon, *out);
  double checksum = 0.0;
  long n = 0;
  {
    CountAllocations c;
    for (int i = 0; i < ticks; ++i, ++t) {
      p.prefetch();  // what a real-time loop with loop.warm_up_us calls before the deadline
      p.push(testing::table_signal(t, 3));
      p.predict(i % 10 == 0 ? kMaxHorizon : kHorizon, *out);
      checksum += static_cast<double>((*out)[kHorizon - 1][0]);
    }
    n = c.count();
  }
  EXPECT_EQ(n, 0) << p.name() << " allocated during " << ticks << " ticks";
  EXPECT_TRUE(std::isfinite(checksum)) << p.name();
}

TEST(NoAllocation, FloatIteratedPredictor) {
  auto p = std::make_unique<FloatIteratedPredictor>(testing::random_mlp(1, Activation::tanh, 1.0));
  expect_no_allocation(*p, true);
}

TEST(NoAllocation, FloatPlainPredictor) {
  auto p = std::make_unique<FloatPlainPredictor>(testing::random_mlp(2, Activation::relu, 1.2));
  expect_no_allocation(*p, true);
}

TEST(NoAllocation, Poly8Predictor) {
  auto p = std::make_unique<Poly8Predictor>();
  expect_no_allocation(*p, false);
}

TEST(NoAllocation, ConstVelPredictor) {
  auto p = std::make_unique<ConstVelPredictor>();
  expect_no_allocation(*p, false);
}

TEST(NoAllocation, ConstAccelPredictor) {
  auto p = std::make_unique<ConstAccelPredictor>();
  expect_no_allocation(*p, false);
}

TEST(NoAllocation, KalmanCvPredictor) {
  auto p = std::make_unique<KalmanCvPredictor>(KalmanNoise{0.5, 1e-5});
  expect_no_allocation(*p, false);
}

TEST(NoAllocation, KalmanCaPredictor) {
  auto p = std::make_unique<KalmanCaPredictor>(KalmanNoise{5.0, 1e-5});
  expect_no_allocation(*p, false);
}

// Its map is allocated in the constructor.
TEST(NoAllocation, PolyPredictor) {
  auto p = std::make_unique<PolyPredictor>(2, 40);
  expect_no_allocation(*p, false);
}

// The run-time guard around a float MLP: scoring, blending and its pending ring are allocated in
// the constructor.
TEST(NoAllocation, GuardedPredictor) {
  auto p = std::make_unique<GuardedPredictor>(
      std::make_unique<FloatIteratedPredictor>(testing::random_mlp(3, Activation::tanh, 1.0)), GuardConfig{});
  expect_no_allocation(*p, true);
  EXPECT_GT(p->state().scored_steps, 0u);
}

// e1's integer predictor (estimator/mlp_fixed.hpp), both modes, on a reference model.
TEST(NoAllocation, FixedIteratedPredictor) {
  const ModelFile model = make_reference_model({.seed = 5, .activation = Activation::tanh});
  auto net = std::make_unique<FixedMlp>();
  ASSERT_EQ(net->init(model), "");
  for (const auto mode : {FixedIteratedPredictor::Mode::carry, FixedIteratedPredictor::Mode::plain}) {
    auto p = std::make_unique<FixedIteratedPredictor>(*net, mode);
    expect_no_allocation(*p, true);
  }
}

// The warm-up read before the deadline changes no result, bit for bit: a predictor prefetched
// before every tick and its twin that never is give the same rollouts (float and fixed point).
void expect_prefetch_changes_nothing(Predictor& warmed, Predictor& cold) {
  auto a = std::make_unique<Prediction>();
  auto b = std::make_unique<Prediction>();
  for (long t = 0; t < kWindow + 40; ++t) {
    warmed.prefetch();
    warmed.push(testing::table_signal(t, 9));
    cold.push(testing::table_signal(t, 9));
    if (!cold.ready()) continue;
    warmed.prefetch();
    warmed.predict(kMaxHorizon, *a);
    cold.predict(kMaxHorizon, *b);
    ASSERT_EQ(std::memcmp(a.get(), b.get(), sizeof(Prediction)), 0)
        << warmed.name() << " tick " << t;
  }
}

TEST(Prefetch, ChangesNoResult) {
  const MlpWeights w = testing::random_mlp(4, Activation::tanh, 1.0);
  auto f1 = std::make_unique<FloatIteratedPredictor>(w);
  auto f2 = std::make_unique<FloatIteratedPredictor>(w);
  expect_prefetch_changes_nothing(*f1, *f2);
  const ModelFile model = make_reference_model({.seed = 6, .activation = Activation::tanh});
  auto net = std::make_unique<FixedMlp>();
  ASSERT_EQ(net->init(model), "");
  auto q1 = std::make_unique<FixedIteratedPredictor>(*net);
  auto q2 = std::make_unique<FixedIteratedPredictor>(*net);
  expect_prefetch_changes_nothing(*q1, *q2);
}

}  // namespace
}  // namespace tandem::est
