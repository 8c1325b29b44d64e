// One benchmark iteration = one controller tick: push the newest sample, predict 50 steps
// (BM_ForwardFloat: a single forward pass). Random weights of the paper's sizes: the time does
// not depend on the values, except that relu is used throughout.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <memory>
#include <string>

#include "estimator/baselines.hpp"
#include "estimator/denormals.hpp"
#include "estimator/guarded_predictor.hpp"
#include "estimator/iterated_predictor.hpp"
#include "estimator/mlp_fixed.hpp"
#include "estimator/mlp_float.hpp"
#include "estimator/random_mlp.hpp"
#include "estimator/reference_model.hpp"
#include "estimator/window.hpp"

namespace tandem::est {
namespace {

const MlpWeights& bench_weights() {
  static const MlpWeights w = testing::random_mlp(2024, Activation::relu, 1.2);
  return w;
}

void run_ticks(benchmark::State& state, Predictor& p) {
  flush_denormals();
  long t = 0;
  for (; t < kWindow; ++t) p.push(testing::table_signal(t, 1));
  auto out = std::make_unique<Prediction>();
  for (auto _ : state) {
    p.push(testing::table_signal(t++, 1));
    p.predict(kHorizon, *out);
    benchmark::DoNotOptimize(out->data());
    benchmark::ClobberMemory();
  }
}

void BM_RolloutFloatReuse(benchmark::State& state) {
  FloatIteratedPredictor p(bench_weights());
  run_ticks(state, p);
}
BENCHMARK(BM_RolloutFloatReuse)->Unit(benchmark::kMicrosecond);

void BM_RolloutFloatPlain(benchmark::State& state) {
  FloatPlainPredictor p(bench_weights());
  run_ticks(state, p);
}
BENCHMARK(BM_RolloutFloatPlain)->Unit(benchmark::kMicrosecond);

// The firmware's default: BM_RolloutFloatReuse behind the runtime guard (shipped GuardConfig),
// so the pair's ratio is the guard's cost per tick. After the window, 2000 warm-up ticks fill
// the guard's statistics and open its gate on this signal, as in a running task.
void BM_RolloutFloatGuarded(benchmark::State& state) {
  GuardedPredictor p(std::make_unique<FloatIteratedPredictor>(bench_weights()), GuardConfig{});
  auto out = std::make_unique<Prediction>();
  long t = 0;
  for (; t < kWindow + 2000; ++t) {
    p.push(testing::table_signal(t, 1));
    if (p.ready()) p.predict(kHorizon, *out);
  }
  flush_denormals();
  for (auto _ : state) {
    p.push(testing::table_signal(t++, 1));
    p.predict(kHorizon, *out);
    benchmark::DoNotOptimize(out->data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_RolloutFloatGuarded)->Unit(benchmark::kMicrosecond);

// e1's integer predictor with its carried layer-0 sums, on a reference model (its tanh table
// and requantisation make the time value-independent as well).
void BM_RolloutFixed(benchmark::State& state) {
  const ModelFile model = make_reference_model({.seed = 1, .activation = Activation::relu});
  auto net = std::make_unique<FixedMlp>();
  if (const std::string err = net->init(model); !err.empty()) {
    state.SkipWithError(err.c_str());
    return;
  }
  auto p = std::make_unique<FixedIteratedPredictor>(*net);
  run_ticks(state, *p);
}
BENCHMARK(BM_RolloutFixed)->Unit(benchmark::kMicrosecond);

void BM_RolloutPoly8(benchmark::State& state) {
  auto p = std::make_unique<Poly8Predictor>();
  run_ticks(state, *p);
}
BENCHMARK(BM_RolloutPoly8)->Unit(benchmark::kMicrosecond);

void BM_ForwardFloat(benchmark::State& state) {
  flush_denormals();
  const MlpFloat mlp(bench_weights());
  Window win;
  for (long t = 0; t < kWindow; ++t) win.push(testing::table_signal(t, 1));
  float out[kChannels];
  for (auto _ : state) {
    mlp.forward(win.data(), out);
    benchmark::DoNotOptimize(out);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ForwardFloat)->Unit(benchmark::kMicrosecond);

// "What a generic engine does": the same network as dynamic column-major Eigen matrices and
// plain matrix-vector products, 50 full passes over a window copy, no reuse, no padding.
// Temporaries are preallocated so the comparison is about arithmetic, not malloc.
class EigenReference {
 public:
  explicit EigenReference(const MlpWeights& w) {
    for (int l = 0; l < MlpWeights::kLayers; ++l) {
      const auto li = static_cast<std::size_t>(l);
      const int in = MlpWeights::kSizes[li], out = MlpWeights::kSizes[li + 1];
      // MlpWeights is row-major out x in; Eigen's default is column-major.
      w_[li] = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          w.w[li].data(), out, in);
      b_[li] = Eigen::Map<const Eigen::VectorXf>(w.b[li].data(), out);
      h_[li].resize(out);
    }
    scaler_ = w.scaler;
    buf_.setZero((kWindow + kHorizon) * kChannels);
  }
  void push(const Sample& x) {
    Sample z;
    for (int c = 0; c < kChannels; ++c) z[static_cast<std::size_t>(c)] = (x[static_cast<std::size_t>(c)] - scaler_.mean[static_cast<std::size_t>(c)]) / scaler_.std[static_cast<std::size_t>(c)];
    win_.push(z);
  }
  void predict(Prediction& out) {
    buf_.head(kInputs) = Eigen::Map<const Eigen::VectorXf>(win_.data(), kInputs);
    for (int s = 0; s < kHorizon; ++s) {
      h_[0].noalias() = w_[0] * buf_.segment(s * kChannels, kInputs);
      h_[0] += b_[0];
      relu(h_[0]);
      for (std::size_t l = 1; l < 3; ++l) {
        h_[l].noalias() = w_[l] * h_[l - 1];
        h_[l] += b_[l];
        relu(h_[l]);
      }
      h_[3].noalias() = w_[3] * h_[2];
      h_[3] += b_[3];
      buf_.segment((kWindow + s) * kChannels, kChannels) = h_[3];
      for (int c = 0; c < kChannels; ++c)
        out[static_cast<std::size_t>(s)][static_cast<std::size_t>(c)] = h_[3][c] * scaler_.std[static_cast<std::size_t>(c)] + scaler_.mean[static_cast<std::size_t>(c)];
    }
  }

 private:
  // A loop, not cwiseMax: with AVX-512 enabled GCC 12 raises a false -Wmaybe-uninitialized
  // inside Eigen's dynamic-size max. 100 compares are noise next to the products.
  static void relu(Eigen::VectorXf& h) {
    for (Eigen::Index i = 0; i < h.size(); ++i) h[i] = h[i] > 0.0f ? h[i] : 0.0f;
  }

  std::array<Eigen::MatrixXf, MlpWeights::kLayers> w_;
  std::array<Eigen::VectorXf, MlpWeights::kLayers> b_, h_;
  Eigen::VectorXf buf_;
  Scaler scaler_;
  Window win_;
};

void BM_RolloutEigenReference(benchmark::State& state) {
  flush_denormals();
  EigenReference ref(bench_weights());
  long t = 0;
  for (; t < kWindow; ++t) ref.push(testing::table_signal(t, 1));
  auto out = std::make_unique<Prediction>();
  for (auto _ : state) {
    ref.push(testing::table_signal(t++, 1));
    ref.predict(*out);
    benchmark::DoNotOptimize(out->data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_RolloutEigenReference)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace tandem::est

BENCHMARK_MAIN();
