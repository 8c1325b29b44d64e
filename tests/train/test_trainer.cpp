// A tiny synthetic set and tiny training runs: the loss falls, runs repeat for a seed, the
// exported model file loads in the runtime, the runtime forward pass equals libtorch's, and a
// checkpoint resumes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "estimator/mlp_float.hpp"
#include "estimator/model_file.hpp"
#include "estimator/quant.hpp"
#include "estimator/scaler.hpp"
#include "tools/train/linear_init.hpp"
#include "tools/train/trainer.hpp"
#include "tools/train/windows.hpp"

namespace tandem::train {
namespace {

// Portable uniform in [0, 1) from the raw engine (std:: distributions differ across libstdc++).
double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

// Smooth table motion: per axis two sinusoids; acceleration is the analytic derivative.
Series synth_trial(std::mt19937_64& rng, int samples) {
  constexpr double kTwoPi = 6.283185307179586;
  std::array<std::array<double, 6>, 3> p{};  // amp1, f1, ph1, amp2, f2, ph2 per axis
  for (auto& a : p) {
    a = {0.1 + 0.4 * uniform01(rng), 0.2 + 0.6 * uniform01(rng), kTwoPi * uniform01(rng),
         0.05 + 0.1 * uniform01(rng), 0.8 + 0.8 * uniform01(rng), kTwoPi * uniform01(rng)};
  }
  Series s(static_cast<std::size_t>(samples));
  for (int i = 0; i < samples; ++i) {
    const double t = i * est::kSamplePeriodS;
    for (int ax = 0; ax < 3; ++ax) {
      const auto& a = p[static_cast<std::size_t>(ax)];
      const double w1 = kTwoPi * a[1], w2 = kTwoPi * a[4];
      const double v = a[0] * std::sin(w1 * t + a[2]) + a[3] * std::sin(w2 * t + a[5]);
      const double acc = a[0] * w1 * std::cos(w1 * t + a[2]) + a[3] * w2 * std::cos(w2 * t + a[5]);
      s[static_cast<std::size_t>(i)][static_cast<std::size_t>(ax)] = static_cast<float>(v);
      s[static_cast<std::size_t>(i)][static_cast<std::size_t>(ax + 3)] = static_cast<float>(acc);
    }
  }
  return s;
}

est::Scaler fit(const std::vector<Series>& trials) {
  std::array<double, 6> sum{}, sq{};
  double n = 0.0;
  for (const auto& t : trials)
    for (const auto& x : t) {
      for (std::size_t c = 0; c < 6; ++c) {
        const double v = static_cast<double>(x[c]);
        sum[c] += v;
        sq[c] += v * v;
      }
      n += 1.0;
    }
  est::Scaler s;
  for (std::size_t c = 0; c < 6; ++c) {
    const double m = sum[c] / n;
    s.mean[c] = static_cast<float>(m);
    s.std[c] = static_cast<float>(std::sqrt(std::max(1e-12, sq[c] / n - m * m)));
  }
  return s;
}

const TrainData& tiny_data() {
  static const TrainData d = [] {
    TrainData out;
    std::mt19937_64 rng(7);
    for (int i = 0; i < 40; ++i) out.train.push_back(synth_trial(rng, 400));
    for (int i = 0; i < 8; ++i) out.val.push_back(synth_trial(rng, 400));
    out.scaler = fit(out.train);
    return out;
  }();
  return d;
}

TrainOptions tiny_options() {
  TrainOptions o;
  // The tests below train from the persistence start (the loss has somewhere to fall from);
  // the linear start, the default, has its own tests at the end.
  o.init = Init::persistence;
  o.seed = 3;
  o.threshold = 0.05;
  o.min_stage_batches = 150;
  o.stage_batches = 1500;
  o.max_stage = 2;
  o.eval_windows = 64;
  o.max_minutes = 2.0;
  o.progress = false;
  return o;
}

std::string temp_path(const char* name) {
  return (std::filesystem::temp_directory_path() / name).string();
}

TEST(Trainer, EngelLossFallsAndBeatsUntrainedNetwork) {
  TrainOptions o = tiny_options();
  o.init = Init::random;  // from noise, so the loss has somewhere to fall from
  est::MlpWeights w;
  TrainReport r;
  std::string err;
  ASSERT_TRUE(train_mlp(tiny_data(), o, w, r, err)) << err;
  ASSERT_GE(r.history.size(), 3u);
  EXPECT_TRUE(r.one_step_converged);
  EXPECT_LT(r.history.back().val_loss, 0.2 * r.history.front().val_loss);
  EXPECT_LT(r.history.back().train_loss, 0.2 * r.history.front().train_loss);

  // Same seed, zero batches: the initial network's 50-step metric is far worse.
  TrainOptions untrained = o;
  untrained.stage_batches = 0;
  est::MlpWeights w0;
  TrainReport r0;
  ASSERT_TRUE(train_mlp(tiny_data(), untrained, w0, r0, err)) << err;
  EXPECT_FALSE(r0.one_step_converged);
  EXPECT_LT(r.val.mlp_mse, 0.5 * r0.val.mlp_mse);
  for (int c = 0; c < est::kChannels; ++c) EXPECT_EQ(w.scaler.std[c], tiny_data().scaler.std[c]);
}

TEST(Trainer, PersistenceInitIsConstantVelocityAndTrainingBeatsIt) {
  TrainOptions o = tiny_options();
  o.stage_batches = 0;
  est::MlpWeights w0;
  TrainReport r0;
  std::string err;
  ASSERT_TRUE(train_mlp(tiny_data(), o, w0, r0, err)) << err;
  // Carrier units copy the newest sample; the small random units add a little.
  EXPECT_NEAR(r0.val.mlp_mse, r0.val.const_vel_mse, 0.05 * r0.val.const_vel_mse);

  o = tiny_options();
  est::MlpWeights w;
  TrainReport r;
  ASSERT_TRUE(train_mlp(tiny_data(), o, w, r, err)) << err;
  EXPECT_LT(r.val.mlp_mse, 0.5 * r0.val.mlp_mse);
}

TEST(Trainer, SameSeedSameWeights) {
  TrainOptions o = tiny_options();
  o.max_stage = 1;
  est::MlpWeights a, b;
  TrainReport ra, rb;
  std::string err;
  ASSERT_TRUE(train_mlp(tiny_data(), o, a, ra, err)) << err;
  ASSERT_TRUE(train_mlp(tiny_data(), o, b, rb, err)) << err;
  EXPECT_EQ(ra.batches, rb.batches);
  for (int l = 0; l < est::MlpWeights::kLayers; ++l) {
    EXPECT_EQ(a.w[l], b.w[l]) << "layer " << l;
    EXPECT_EQ(a.b[l], b.b[l]) << "layer " << l;
  }
  o.seed = 4;
  est::MlpWeights c;
  TrainReport rc;
  ASSERT_TRUE(train_mlp(tiny_data(), o, c, rc, err)) << err;
  EXPECT_NE(a.w[0], c.w[0]);
}

// The batch budget ends a run at the same batch whatever the machine's load, and is reported
// apart from the wall-clock budget; the weights are those of an uninterrupted run's start.
TEST(Trainer, BatchBudgetStopsAtTheSameBatchEveryTime) {
  TrainOptions o = tiny_options();
  o.max_stage = 3;
  TrainReport full;
  est::MlpWeights w;
  std::string err;
  ASSERT_TRUE(train_mlp(tiny_data(), o, w, full, err)) << err;
  ASSERT_GT(full.batches, 40);
  EXPECT_FALSE(full.stopped_by_batches);
  o.max_batches = full.batches / 2;
  TrainReport a, b;
  est::MlpWeights wa, wb;
  ASSERT_TRUE(train_mlp(tiny_data(), o, wa, a, err)) << err;
  ASSERT_TRUE(train_mlp(tiny_data(), o, wb, b, err)) << err;
  EXPECT_TRUE(a.stopped_by_batches);
  EXPECT_TRUE(a.stopped_by_time);  // the same ending as a time budget
  EXPECT_EQ(a.failed_stage, -1);
  EXPECT_EQ(a.batches, o.max_batches);
  EXPECT_EQ(b.batches, a.batches);
  EXPECT_LE(a.stages_converged, full.stages_converged);
  for (int l = 0; l < est::MlpWeights::kLayers; ++l) EXPECT_EQ(wa.w[l], wb.w[l]) << "layer " << l;
}

TEST(Trainer, RolloutLossFalls) {
  TrainOptions o = tiny_options();
  o.method = Method::rollout;
  o.rollout_steps = 10;
  o.rollout_batches = 200;
  o.eval_every_batches = 100;
  est::MlpWeights w;
  TrainReport r;
  std::string err;
  ASSERT_TRUE(train_mlp(tiny_data(), o, w, r, err)) << err;
  EXPECT_TRUE(r.one_step_converged);
  // The history's rollout part (stage 1) measures the 10-step loss.
  double first = -1.0, last = -1.0;
  for (const auto& p : r.history)
    if (p.stage == 1) {
      if (first < 0.0) first = p.val_loss;
      last = p.val_loss;
    }
  ASSERT_GT(first, 0.0);
  EXPECT_LT(last, first);
  EXPECT_TRUE(std::isfinite(r.val.mlp_mse));
}

TEST(Trainer, ExportedModelLoadsAndRuntimeEqualsTorch) {
  TrainOptions o = tiny_options();
  o.max_stage = 1;
  est::MlpWeights w;
  TrainReport r;
  std::string err;
  ASSERT_TRUE(train_mlp(tiny_data(), o, w, r, err)) << err;

  est::ModelFile m{w, est::quantize(w)};
  const std::string path = temp_path("tandem_train_test.tdm");
  ASSERT_EQ(est::save_model(path, m), "");
  est::ModelLoad loaded = est::load_model(path);
  ASSERT_TRUE(loaded) << loaded.error;
  std::filesystem::remove(path);
  const est::MlpWeights& lw = loaded.model->weights;
  for (int l = 0; l < est::MlpWeights::kLayers; ++l) EXPECT_EQ(lw.w[l], w.w[l]);

  est::MlpFloat runtime(lw);
  // Real windows from the validation trials, z-scored the way the predictors do it.
  const Series& s = tiny_data().val[0];
  double worst = 0.0;
  for (int start = 0; start + est::kWindow <= static_cast<int>(s.size()); start += 97) {
    std::vector<float> z(est::kInputs);
    for (int p = 0; p < est::kWindow; ++p) {
      const est::Sample zs = est::normalize(lw.scaler, s[static_cast<std::size_t>(start + p)]);
      for (int c = 0; c < est::kChannels; ++c) z[static_cast<std::size_t>(p * 6 + c)] = zs[c];
    }
    std::vector<float> torch_out;
    ASSERT_TRUE(torch_forward(lw, z, torch_out, err)) << err;
    float rt_out[est::kChannels];
    runtime.forward(z.data(), rt_out);
    for (int c = 0; c < est::kChannels; ++c) {
      worst = std::max(worst, std::fabs(static_cast<double>(rt_out[c]) -
                                        static_cast<double>(torch_out[static_cast<std::size_t>(c)])));
    }
  }
  EXPECT_LE(worst, 1e-5);
}

TEST(Trainer, CheckpointResumesLaterStages) {
  TrainOptions o = tiny_options();
  o.max_stage = 1;
  o.checkpoint_path = temp_path("tandem_train_test.ckpt");
  est::MlpWeights w1;
  TrainReport r1;
  std::string err;
  ASSERT_TRUE(train_mlp(tiny_data(), o, w1, r1, err)) << err;
  ASSERT_TRUE(std::filesystem::exists(o.checkpoint_path));
  ASSERT_EQ(r1.stages_converged, 1);

  TrainOptions more = o;
  more.max_stage = 2;
  more.resume_path = o.checkpoint_path;
  more.checkpoint_path.clear();
  est::MlpWeights w2;
  TrainReport r2;
  ASSERT_TRUE(train_mlp(tiny_data(), more, w2, r2, err)) << err;
  EXPECT_EQ(r2.stages_converged, 2);
  EXPECT_GT(r2.batches, r1.batches);
  EXPECT_GE(r2.seconds, r1.seconds);
  EXPECT_LE(r2.val.mlp_mse, r1.val.mlp_mse);  // best-so-far carried over

  TrainOptions wrong = more;
  wrong.method = Method::rollout;
  EXPECT_FALSE(train_mlp(tiny_data(), wrong, w2, r2, err));
  EXPECT_NE(err.find("'method'"), std::string::npos) << err;
  // Another start or freezing would continue a different experiment (and frozen carriers
  // would move under Adam moments from unfrozen steps).
  TrainOptions other = more;
  other.freeze_linear = true;
  EXPECT_FALSE(train_mlp(tiny_data(), other, w2, r2, err));
  EXPECT_NE(err.find("'setup'"), std::string::npos) << err;
  std::filesystem::remove(o.checkpoint_path);
}

TEST(Trainer, TooShortTrialsFailWithMessage) {
  TrainData d = tiny_data();
  for (auto& t : d.val) t.resize(100);
  est::MlpWeights w;
  TrainReport r;
  std::string err;
  EXPECT_FALSE(train_mlp(d, tiny_options(), w, r, err));
  EXPECT_NE(err.find("validation"), std::string::npos) << err;
}

// One-step prediction of `fit` on every 7th window of `inputs`, scored against `truth` (z units,
// all channels): the linear map applied in plain C++, independent of the trainer's code.
double one_step_mse(const LinearOneStep& fit, const est::Scaler& sc, const std::vector<Series>& inputs,
                    const std::vector<Series>& truth) {
  double sum = 0.0;
  long n = 0;
  for (std::size_t t = 0; t < inputs.size(); ++t) {
    for (std::size_t s = 0; s + est::kWindow < inputs[t].size(); s += 7) {
      for (int c = 0; c < est::kChannels; ++c) {
        const auto uc = static_cast<std::size_t>(c);
        double y = fit.b[uc];
        for (int k = 0; k < est::kWindow; ++k) {
          const est::Sample z = est::normalize(sc, inputs[t][s + static_cast<std::size_t>(k)]);
          for (int i = 0; i < est::kChannels; ++i) {
            y += static_cast<double>(fit.w[uc * est::kInputs + static_cast<std::size_t>(k * 6 + i)]) *
                 static_cast<double>(z[static_cast<std::size_t>(i)]);
          }
        }
        const double want = est::normalize(sc, truth[t][s + est::kWindow])[uc];
        sum += (y - want) * (y - want);
        ++n;
      }
    }
  }
  return sum / static_cast<double>(n);
}

std::vector<Series> with_noise(const std::vector<Series>& trials, double sd_v, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Series> out = trials;
  for (auto& t : out)
    for (auto& x : t)
      for (std::size_t c = 0; c < 6; ++c) {
        // Box-Muller from the raw engine, portable across standard libraries.
        const double u1 = 1.0 - uniform01(rng), u2 = uniform01(rng);
        const double g = std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
        x[c] += static_cast<float>((c < 3 ? sd_v : 10.0 * sd_v) * g);
      }
  return out;
}

TEST(LinearInit, FitsSinusoidsAndIsExactlyTheNetworksStart) {
  const TrainData& d = tiny_data();
  LinearOneStep fit;
  std::string err;
  ASSERT_TRUE(fit_linear_one_step(d.train, {}, d.scaler, 5, 1e-6, fit, err)) << err;
  // Sums of sinusoids obey a linear recurrence: the one-step error is tiny next to the
  // persistence error (the z-score of one 5 ms step of change).
  LinearOneStep persistence;
  persistence.w.assign(static_cast<std::size_t>(est::kChannels) * est::kInputs, 0.0f);
  for (int c = 0; c < est::kChannels; ++c) {
    persistence.w[static_cast<std::size_t>(c) * est::kInputs + static_cast<std::size_t>((est::kWindow - 1) * 6 + c)] = 1.0f;
  }
  const double lin = one_step_mse(fit, d.scaler, d.val, d.val);
  const double pers = one_step_mse(persistence, d.scaler, d.val, d.val);
  EXPECT_LT(lin, 1e-3 * pers) << lin << " vs persistence " << pers;

  // The default start is this fit inside the network: zero batches, and the 50-step metric
  // is far below constant velocity; libtorch's forward pass equals the linear map.
  TrainOptions o = tiny_options();
  o.init = Init::linear;
  o.stage_batches = 0;
  o.linear_ridge = 1e-6;
  est::MlpWeights w;
  TrainReport r;
  ASSERT_TRUE(train_mlp(d, o, w, r, err)) << err;
  EXPECT_LT(r.val.mlp_mse, 0.01 * r.val.const_vel_mse);
  const Series& s = d.val[1];
  for (std::size_t start = 0; start + est::kWindow < s.size(); start += 60) {
    std::vector<float> z(est::kInputs);
    for (int p = 0; p < est::kWindow; ++p) {
      const est::Sample zs = est::normalize(d.scaler, s[start + static_cast<std::size_t>(p)]);
      for (int c = 0; c < est::kChannels; ++c) z[static_cast<std::size_t>(p * 6 + c)] = zs[static_cast<std::size_t>(c)];
    }
    std::vector<float> net_out;
    ASSERT_TRUE(torch_forward(w, z, net_out, err)) << err;
    for (int c = 0; c < est::kChannels; ++c) {
      const auto uc = static_cast<std::size_t>(c);
      double y = fit.b[uc];
      for (int i = 0; i < est::kInputs; ++i) {
        y += static_cast<double>(fit.w[uc * est::kInputs + static_cast<std::size_t>(i)]) * static_cast<double>(z[static_cast<std::size_t>(i)]);
      }
      EXPECT_NEAR(static_cast<double>(net_out[uc]), y, 1e-4 * (1.0 + std::fabs(y))) << "window " << start << " channel " << c;
    }
  }
}

TEST(LinearInit, NoisyCopyMakesTheFitRobustToNoisyInputs) {
  const TrainData& d = tiny_data();
  const std::vector<Series> train_noisy = with_noise(d.train, 0.01, 11);
  const std::vector<Series> val_noisy = with_noise(d.val, 0.01, 12);
  LinearOneStep clean_fit, robust_fit;
  std::string err;
  ASSERT_TRUE(fit_linear_one_step(d.train, {}, d.scaler, 5, 1e-6, clean_fit, err)) << err;
  ASSERT_TRUE(fit_linear_one_step(d.train, train_noisy, d.scaler, 5, 1e-6, robust_fit, err)) << err;
  // Fed noisy windows (targets measured), the fit that saw noise predicts far better; on
  // clean windows it gives up a little.
  const double clean_on_noisy = one_step_mse(clean_fit, d.scaler, val_noisy, d.val);
  const double robust_on_noisy = one_step_mse(robust_fit, d.scaler, val_noisy, d.val);
  EXPECT_LT(robust_on_noisy, 0.5 * clean_on_noisy) << robust_on_noisy << " vs " << clean_on_noisy;
  EXPECT_GT(one_step_mse(robust_fit, d.scaler, d.val, d.val), one_step_mse(clean_fit, d.scaler, d.val, d.val));
}

TEST(LinearInit, BadInputsFailWithMessage) {
  const TrainData& d = tiny_data();
  LinearOneStep fit;
  std::string err;
  std::vector<Series> short_copy = d.train;
  short_copy[3].resize(200);
  EXPECT_FALSE(fit_linear_one_step(d.train, short_copy, d.scaler, 5, 1e-3, fit, err));
  EXPECT_NE(err.find("noisy trial 3"), std::string::npos) << err;
  EXPECT_FALSE(fit_linear_one_step(d.train, {d.train[0]}, d.scaler, 5, 1e-3, fit, err));
  EXPECT_NE(err.find("1 noisy trials for 40"), std::string::npos) << err;
  EXPECT_FALSE(fit_linear_one_step({d.train[0]}, {}, d.scaler, 5, 1e-3, fit, err));
  EXPECT_NE(err.find("need at least 901"), std::string::npos) << err;

  TrainOptions o = tiny_options();
  o.init = Init::linear;
  o.activation = est::Activation::tanh;
  est::MlpWeights w;
  TrainReport r;
  EXPECT_FALSE(train_mlp(d, o, w, r, err));
  EXPECT_NE(err.find("init linear needs relu"), std::string::npos) << err;
  TrainData bad = d;
  bad.train_noisy = short_copy;
  o.activation = est::Activation::relu;
  EXPECT_FALSE(train_mlp(bad, o, w, r, err));
  EXPECT_NE(err.find("noisy"), std::string::npos) << err;
  o.init = Init::random;
  o.freeze_linear = true;
  EXPECT_FALSE(train_mlp(d, o, w, r, err));
  EXPECT_NE(err.find("freeze-linear needs a carrier start"), std::string::npos) << err;
}

// Inputs come from the noisy copy in the share asked for; targets never do.
TEST(WindowSet, NoisyCopyFeedsInputsOnly) {
  const TrainData& d = tiny_data();
  std::vector<Series> shifted = d.train;
  for (auto& t : shifted)
    for (auto& x : t) x[0] += 1.0f;  // vx + 1 m/s: a known, visible "noise"
  WindowSet set;
  std::string err;
  ASSERT_TRUE(set.build(d.train, d.scaler, 51, "training", err, &shifted)) << err;
  auto gen = at::detail::createCPUGenerator(9);
  const Seqs none = set.sample(64, gen, 0.0);
  EXPECT_TRUE(torch::equal(none.input, none.target));
  const Seqs all = set.sample(64, gen, 1.0);
  const auto diff = all.input - all.target;
  const float want = 1.0f / d.scaler.std[0];
  EXPECT_NEAR(diff.select(2, 0).min().item<float>(), want, 1e-3f * want);
  EXPECT_NEAR(diff.select(2, 0).max().item<float>(), want, 1e-3f * want);
  EXPECT_EQ(diff.narrow(2, 1, 5).abs().max().item<float>(), 0.0f);
  const Seqs half = set.sample(1000, gen, 0.5);
  const long noisy_rows = ((half.input - half.target).abs().amax({1, 2}) > 0.0f).sum().item<long>();
  EXPECT_GT(noisy_rows, 420);
  EXPECT_LT(noisy_rows, 580);

  std::vector<Series> short_copy = d.train;
  short_copy.pop_back();
  EXPECT_FALSE(set.build(d.train, d.scaler, 51, "training", err, &short_copy));
  EXPECT_NE(err.find("noisy copy"), std::string::npos) << err;
}

TEST(Trainer, FreezeLinearKeepsTheCarriersAndTrainsTheRest) {
  TrainOptions o = tiny_options();  // persistence start: training has something to add
  o.freeze_linear = true;
  TrainOptions start = o;
  start.stage_batches = 0;
  est::MlpWeights w0, w;
  TrainReport r0, r;
  std::string err;
  ASSERT_TRUE(train_mlp(tiny_data(), start, w0, r0, err)) << err;
  ASSERT_TRUE(train_mlp(tiny_data(), o, w, r, err)) << err;
  EXPECT_LT(r.val.mlp_mse, 0.5 * r0.val.mlp_mse);  // the other units learnt
  constexpr std::size_t kCarriers = 12;
  for (int l = 0; l < 3; ++l) {
    const auto in = static_cast<std::size_t>(est::MlpWeights::kSizes[l]);
    const auto lu = static_cast<std::size_t>(l);
    for (std::size_t u = 0; u < kCarriers; ++u) {
      for (std::size_t i = 0; i < in; ++i) ASSERT_EQ(w.w[lu][u * in + i], w0.w[lu][u * in + i]) << l << " " << u << " " << i;
      EXPECT_EQ(w.b[lu][u], w0.b[lu][u]);
    }
    EXPECT_NE(w.w[lu], w0.w[lu]) << "layer " << l << " did not train at all";
  }
  for (std::size_t c = 0; c < 6; ++c) {
    for (std::size_t u = 0; u < kCarriers; ++u) EXPECT_EQ(w.w[3][c * 100 + u], w0.w[3][c * 100 + u]);
  }
}

TEST(Trainer, NoiseAugmentedTrainingRunsFromTheLinearStart) {
  TrainData d = tiny_data();
  d.train_noisy = with_noise(d.train, 0.01, 13);
  TrainOptions o = tiny_options();
  o.init = Init::linear;
  o.max_stage = 1;
  est::MlpWeights w;
  TrainReport r;
  std::string err;
  ASSERT_TRUE(train_mlp(d, o, w, r, err)) << err;
  EXPECT_TRUE(r.one_step_converged);
  EXPECT_LT(r.val.mlp_mse, 0.2 * r.val.const_vel_mse);
}

}  // namespace
}  // namespace tandem::train
