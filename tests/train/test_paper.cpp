// The paper's procedure (TrainOptions::paper, `tandem-lab train --paper`) on tiny synthetic
// series: exactly k predicted steps at stage k, one prediction cache per stage, the summed
// loss, no minimum batches, the failing stage reported, stages past 50; and the shipped path
// untouched by the paper's knobs.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "tools/train/net.hpp"
#include "tools/train/paper.hpp"
#include "tools/train/trainer.hpp"
#include "tools/train/windows.hpp"

namespace tandem::train {
namespace {

double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

// Per axis one sinusoid of velocity, acceleration its derivative (smooth, predictable).
Series sine_trial(std::mt19937_64& rng, int samples) {
  constexpr double kTwoPi = 6.283185307179586;
  std::array<std::array<double, 3>, 3> p{};  // amplitude, frequency, phase per axis
  for (auto& a : p)
    a = {0.1 + 0.3 * uniform01(rng), 0.3 + 0.5 * uniform01(rng), kTwoPi * uniform01(rng)};
  Series s(static_cast<std::size_t>(samples));
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double t = static_cast<double>(i) * est::kSamplePeriodS;
    for (std::size_t ax = 0; ax < 3; ++ax) {
      const double w = kTwoPi * p[ax][1];
      s[i][ax] = static_cast<float>(p[ax][0] * std::sin(w * t + p[ax][2]));
      s[i][ax + 3] = static_cast<float>(p[ax][0] * w * std::cos(w * t + p[ax][2]));
    }
  }
  return s;
}

const TrainData& data() {
  static const TrainData d = [] {
    TrainData out;
    std::mt19937_64 rng(21);
    for (int i = 0; i < 12; ++i) out.train.push_back(sine_trial(rng, 420));
    for (int i = 0; i < 4; ++i) out.val.push_back(sine_trial(rng, 420));
    for (std::size_t c = 0; c < 6; ++c) {
      double sum = 0.0, sq = 0.0, n = 0.0;
      for (const auto& t : out.train)
        for (const auto& x : t) {
          sum += static_cast<double>(x[c]);
          sq += static_cast<double>(x[c]) * static_cast<double>(x[c]);
          n += 1.0;
        }
      out.scaler.mean[c] = static_cast<float>(sum / n);
      out.scaler.std[c] = static_cast<float>(std::sqrt(sq / n - (sum / n) * (sum / n)));
    }
    return out;
  }();
  return d;
}

TrainOptions paper_tiny() {
  TrainOptions o = paper_options(TrainOptions{});
  o.seed = 5;
  o.max_stage = 4;
  o.paper_cache_stride = 10;
  o.eval_windows = 32;
  o.stage_batches = 400;
  o.max_minutes = 2.0;
  o.progress = false;
  return o;
}

// A network with random weights (predictions far from the data) and the tiny training set.
struct Fixture {
  Net net{est::Activation::relu};
  WindowSet set;
  explicit Fixture(int future) {
    torch::manual_seed(11);
    net = Net(est::Activation::relu);
    std::string err;
    EXPECT_TRUE(set.build(data().train, data().scaler, future, "training", err)) << err;
  }
};

TEST(Paper, OptionsAreThePapers) {
  TrainOptions base;
  base.learning_rate = 3e-4;
  base.threshold = 0.07;
  const TrainOptions o = paper_options(base);
  EXPECT_TRUE(o.paper);
  EXPECT_EQ(o.method, Method::engel);
  EXPECT_EQ(o.init, Init::random);
  EXPECT_FALSE(o.freeze_linear);
  EXPECT_EQ(o.noisy_fraction, 0.0);
  EXPECT_EQ(o.input_noise_mm, 0.0);
  EXPECT_EQ(o.loss, Loss::sum);
  EXPECT_EQ(o.accel_weight, 1.0);
  EXPECT_FALSE(o.depth_up_to_k);
  EXPECT_EQ(o.min_stage_batches, 0);
  EXPECT_EQ(o.max_stage, kPaperMaxStage);
  EXPECT_EQ(o.learning_rate, 3e-4);  // what the caller chose stays
  EXPECT_EQ(o.threshold, 0.07);
}

// Stage k's cached window = the measured window rolled k steps on the network's own outputs:
// its oldest 150 - k samples are measured, its newest k are predictions; past k = 150 all are.
TEST(Paper, CacheHoldsExactlyKPredictedStepsPerWindow) {
  for (const int k : {1, 3, 160}) {
    Fixture f(k + 1);
    const auto starts = f.set.strided_starts(37);
    const PredictionCache c = build_prediction_cache(f.net, f.set, starts, k);
    EXPECT_EQ(c.steps_rolled, k);
    const long keep = std::min(k, est::kWindow);
    ASSERT_EQ(c.predicted.size(0), starts.size(0));
    ASSERT_EQ(c.predicted.size(1), keep);

    torch::NoGradGuard ng;
    auto seq = f.set.gather(starts);
    auto want = seq.narrow(1, 0, est::kWindow);
    for (int t = 0; t < k; ++t) want = shift_in(want, predict_next(f.net, want));
    const auto rows = torch::arange(starts.size(0), torch::kInt64);
    const Batch b = cached_windows(f.set, c, rows);
    const auto got = b.input.view({-1, est::kWindow, est::kChannels});
    EXPECT_TRUE(torch::allclose(got, want, 1e-5, 1e-6)) << "k=" << k;
    EXPECT_TRUE(torch::equal(b.target, seq.select(1, est::kWindow + k))) << "k=" << k;
    const long measured = est::kWindow - keep;
    if (measured > 0) {
      EXPECT_TRUE(torch::equal(got.narrow(1, 0, measured), seq.narrow(1, k, measured)));
    }
    // Every predicted sample differs from the measured one it stands for (random network).
    const auto truth = seq.narrow(1, est::kWindow + k - keep, keep);
    const auto same = (got.narrow(1, measured, keep) - truth).abs().amax(2) < 1e-6f;
    EXPECT_EQ(same.sum().item<long>(), 0) << "k=" << k;
  }
}

TEST(Paper, BatchesMixCachedAndOriginalWindows) {
  Fixture f(4);
  const int k = 3;
  const PredictionCache c = build_prediction_cache(f.net, f.set, f.set.strided_starts(50), k);
  auto gen = at::detail::createCPUGenerator(3);
  const auto cached = c.predicted.reshape({c.predicted.size(0), -1});
  // Rows whose newest k samples are one of the cache's entries.
  auto from_cache = [&](const Batch& b) {
    auto newest = b.input.view({b.input.size(0), est::kWindow, est::kChannels})
                      .narrow(1, est::kWindow - k, k)
                      .reshape({b.input.size(0), 1, -1});
    return ((newest - cached.unsqueeze(0)).abs().amax(2) == 0.0f).any(1);
  };
  const Batch half = paper_batch(f.set, c, 32, 0.5, gen);
  ASSERT_EQ(half.input.size(0), 32);
  ASSERT_EQ(half.input.size(1), est::kInputs);
  ASSERT_EQ(half.target.size(1), est::kChannels);
  const auto hit = from_cache(half);
  EXPECT_TRUE(hit.narrow(0, 0, 16).all().item<bool>());
  EXPECT_FALSE(hit.narrow(0, 16, 16).any().item<bool>());
  EXPECT_TRUE(from_cache(paper_batch(f.set, c, 20, 1.0, gen)).all().item<bool>());
  // Stage 0 (k = 0): only original one-step windows.
  const PredictionCache none = build_prediction_cache(f.net, f.set, f.set.strided_starts(50), 0);
  EXPECT_EQ(none.predicted.size(1), 0);
  EXPECT_EQ(paper_batch(f.set, none, 8, 0.5, gen).input.size(0), 8);
}

TEST(Paper, SummedLossIsRowsTimesOutputsTimesMeanAndAdamStepsAlike) {
  torch::manual_seed(2);
  const auto pred = torch::randn({32, 6});
  const auto target = torch::randn({32, 6});
  const auto w = torch::ones({6});
  const double mean = batch_loss(pred, target, w, Loss::mean).item<double>();
  const double sum = batch_loss(pred, target, w, Loss::sum).item<double>();
  EXPECT_NEAR(sum, 32.0 * 6.0 * mean, 1e-5 * sum);

  // Why --paper keeps --lr: Adam divides by the root of the gradient's second moment, so a
  // loss 192x larger takes (up to its epsilon) the same first step.
  auto step_of = [&](Loss loss) {
    torch::manual_seed(4);
    Net net(est::Activation::relu);
    auto before = net->l0->weight.clone();
    torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-3));
    torch::manual_seed(6);
    const auto x = torch::randn({32, est::kInputs});
    const auto y = torch::randn({32, 6});
    auto l = batch_loss(net->forward(x), y, w, loss);
    adam.zero_grad();
    l.backward();
    adam.step();
    return (net->l0->weight - before).detach();
  };
  const auto d_mean = step_of(Loss::mean);
  const auto d_sum = step_of(Loss::sum);
  EXPECT_GT(d_mean.abs().max().item<float>(), 1e-4f);
  EXPECT_LT((d_sum - d_mean).norm().item<float>(), 1e-2f * d_mean.norm().item<float>());
}

// A threshold every batch meets: with no minimum, each stage takes exactly `consecutive`
// batches, and each stage k >= 1 builds its cache once, rolled k steps.
TEST(Paper, EveryStageConvergesInConsecutiveBatchesWithOneCacheEach) {
  TrainOptions o = paper_tiny();
  o.threshold = 1e6;
  o.consecutive = 3;
  est::MlpWeights w;
  TrainReport r;
  std::string err;
  ASSERT_TRUE(train_mlp(data(), o, w, r, err)) << err;
  EXPECT_TRUE(r.one_step_converged);
  EXPECT_EQ(r.stages_converged, 4);
  EXPECT_TRUE(r.reached_max_stage);
  EXPECT_EQ(r.failed_stage, -1);
  EXPECT_FALSE(r.stopped_by_time);
  EXPECT_EQ(r.batches, 5 * 3);
  ASSERT_EQ(r.stages.size(), 5u);
  for (const StageRecord& s : r.stages) {
    EXPECT_EQ(s.batches, 3) << "stage " << s.stage;
    EXPECT_TRUE(s.converged);
    EXPECT_EQ(s.cache_builds, s.stage == 0 ? 0 : 1) << "stage " << s.stage;
    EXPECT_EQ(s.predicted_steps, s.stage) << "stage " << s.stage;
    if (s.stage > 0) {
      EXPECT_GT(s.cache_windows, 100);
    }
  }
  // The result is the network after the last stage, not a pick by metric.
  EXPECT_DOUBLE_EQ(r.val.mlp_mse, r.stages.back().val_mlp_mse);
  ASSERT_EQ(r.val.mlp_by_h.size(), static_cast<std::size_t>(est::kHorizon));
}

TEST(Paper, StageThatCannotConvergeEndsTrainingAndIsItsHorizon) {
  // The one-step phase meets this threshold; stage k's windows, k of whose samples are the
  // network's own, must then be predicted as well, which the budget does not allow at some k.
  TrainOptions o = paper_tiny();
  o.max_stage = 60;
  o.threshold = 0.15;  // on this data: stage 18 is the first that does not make it (3 s)
  o.stage_batches = 400;
  o.paper_cache_stride = 40;
  est::MlpWeights w;
  TrainReport r;
  std::string err;
  ASSERT_TRUE(train_mlp(data(), o, w, r, err)) << err;
  ASSERT_TRUE(r.one_step_converged);
  ASSERT_GE(r.failed_stage, 1);
  EXPECT_LT(r.failed_stage, 60);
  EXPECT_EQ(r.stages_converged, r.failed_stage - 1);
  EXPECT_FALSE(r.stopped_by_time);
  EXPECT_FALSE(r.reached_max_stage);
  ASSERT_EQ(r.stages.size(), static_cast<std::size_t>(r.failed_stage) + 1);
  EXPECT_FALSE(r.stages.back().converged);
  EXPECT_EQ(r.stages.back().batches, 400);

  // Out of time is reported as that, not as a failing stage.
  o.max_minutes = 0.0;
  ASSERT_TRUE(train_mlp(data(), o, w, r, err)) << err;
  EXPECT_TRUE(r.stopped_by_time);
  EXPECT_EQ(r.failed_stage, -1);
  EXPECT_EQ(r.batches, 0);
}

TEST(Paper, StagesContinuePastFiftyUpToTheCap) {
  TrainOptions o = paper_tiny();
  o.max_stage = 55;
  o.threshold = 1e6;
  o.consecutive = 1;
  o.paper_cache_stride = 40;
  est::MlpWeights w;
  TrainReport r;
  std::string err;
  ASSERT_TRUE(train_mlp(data(), o, w, r, err)) << err;
  EXPECT_EQ(r.stages_converged, 55);
  EXPECT_TRUE(r.reached_max_stage);
  EXPECT_EQ(r.stages.back().predicted_steps, 55);

  // Without paper the cap stays 50; with it, trials too short for the stage cap are named.
  TrainOptions shipped;
  shipped.max_stage = 55;
  shipped.progress = false;
  EXPECT_FALSE(train_mlp(data(), shipped, w, r, err));
  EXPECT_NE(err.find("max_stage <= 50"), std::string::npos) << err;
  TrainData short_val = data();
  for (auto& t : short_val.val) t.resize(300);
  o.max_stage = kPaperMaxStage;
  EXPECT_FALSE(train_mlp(short_val, o, w, r, err));
  EXPECT_NE(err.find("max_stage 200 needs trials of at least 351 samples"), std::string::npos)
      << err;
  o = paper_tiny();
  o.checkpoint_path = "/tmp/never_written.ckpt";
  EXPECT_FALSE(train_mlp(data(), o, w, r, err));
  EXPECT_NE(err.find("no checkpoint or resume"), std::string::npos) << err;
}

TEST(Paper, FlatnessOfKnownCurves) {
  const Flatness flat = flatness(std::vector<double>(50, 3.0));
  EXPECT_DOUBLE_EQ(flat.max_over_min, 1.0);
  EXPECT_NEAR(flat.loglog_slope, 0.0, 1e-12);
  std::vector<double> sq;
  for (int h = 1; h <= 50; ++h) sq.push_back(1e-6 * h * h);
  const Flatness f2 = flatness(sq);
  EXPECT_NEAR(f2.max_over_min, 2500.0, 1e-9);
  EXPECT_NEAR(f2.last_over_first, 2500.0, 1e-9);
  EXPECT_NEAR(f2.loglog_slope, 2.0, 1e-9);
  EXPECT_EQ(flatness({1.0, 0.0}).max_over_min, 0.0);
}

// The shipped procedure ignores every paper-only knob, bit for bit.
TEST(Paper, WithoutPaperThePaperKnobsChangeNothing) {
  TrainOptions o;
  o.init = Init::persistence;
  o.seed = 3;
  o.threshold = 0.05;
  o.min_stage_batches = 50;
  o.stage_batches = 400;
  o.max_stage = 2;
  o.eval_windows = 32;
  o.progress = false;
  TrainOptions knobs = o;
  knobs.paper_cache_stride = 7;
  est::MlpWeights a, b;
  TrainReport ra, rb;
  std::string err;
  ASSERT_TRUE(train_mlp(data(), o, a, ra, err)) << err;
  ASSERT_TRUE(train_mlp(data(), knobs, b, rb, err)) << err;
  EXPECT_EQ(ra.batches, rb.batches);
  for (int l = 0; l < est::MlpWeights::kLayers; ++l) EXPECT_EQ(a.w[l], b.w[l]) << "layer " << l;
  for (const StageRecord& s : ra.stages) EXPECT_EQ(s.cache_builds, 0);
}

}  // namespace
}  // namespace tandem::train
