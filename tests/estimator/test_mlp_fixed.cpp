#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "estimator/mlp_fixed.hpp"
#include "estimator/reference_model.hpp"
#include "estimator/scaler.hpp"
#include "support/alloc_counter.hpp"


namespace tandem::est {
namespace {

constexpr auto kSizes = MlpWeights::kSizes;
constexpr std::int64_t kInt32Max = std::numeric_limits<std::int32_t>::max();

const ModelFile& model(Activation a, bool persistence = true) {
  static const ModelFile relu = make_reference_model({.seed = 21, .activation = Activation::relu});
  static const ModelFile tanh = make_reference_model({.seed = 22, .activation = Activation::tanh});
  static const ModelFile raw =
      make_reference_model({.seed = 23, .activation = Activation::tanh, .persistence = false});
  if (!persistence) return raw;
  return a == Activation::relu ? relu : tanh;
}

// One static network per model: ~221 KB each, too big for the stack by design.
const FixedMlp& net(Activation a, bool persistence = true) {
  static FixedMlp nets[3];
  static bool ready[3] = {false, false, false};
  const int k = !persistence ? 2 : (a == Activation::relu ? 0 : 1);
  if (!ready[k]) {
    const std::string err = nets[k].init(model(a, persistence));
    EXPECT_EQ(err, "");
    ready[k] = true;
  }
  return nets[k];
}

std::vector<double> to_z(const Scaler& s, const float* si, int samples) {
  std::vector<float> f(si, si + static_cast<std::size_t>(samples) * kChannels);
  normalize_rows(s, f.data(), samples);
  return {f.begin(), f.end()};
}

TEST(Quantizer, UsesTheInt32BudgetWithoutOverflow) {
  for (Activation a : {Activation::relu, Activation::tanh}) {
    const ModelFile& m = model(a);
    ASSERT_EQ(check_quant(m.weights, m.quant), "");
    for (int l = 0; l < MlpWeights::kLayers; ++l)
      for (int o = 0; o < kSizes[l + 1]; ++o) {
        const std::int64_t bound = accumulator_bound(m.weights, m.quant, l, o);
        int peak = 0;
        for (int i = 0; i < kSizes[l]; ++i)
          peak = std::max(peak, std::abs(static_cast<int>(weight_q(m.weights, m.quant, l, o * kSizes[l] + i))));
        if (l == 0) {
          ASSERT_LE(bound, kInt32Max) << l << "," << o;
          // No precision thrown away: each row's scale is limited either by the int32 budget
          // (nearly used up) or by int16 storage (its largest weight at full scale); all-zero
          // rows (silent units) have nothing to lose.
          EXPECT_TRUE(bound == 0 || static_cast<double>(bound) > 0.97 * kInt32Max || peak >= kQMax - 1)
              << "layer " << l << " row " << o << ": bound " << bound << ", peak " << peak;
        } else {
          // Each int16 half's sum fits an int32; the power-of-two scale gives up at most one
          // bit: half the budget or half of int16 storage is used.
          ASSERT_LE(bound, kInt32Max) << l << "," << o;
          ASSERT_GE(row_shift(m.weights, m.quant, l, o), l == MlpWeights::kLayers - 1 ? kCarryFracBits : 0);
          EXPECT_TRUE(peak == 0 || peak > kQMax / 2 || static_cast<double>(bound) > 0.48 * kInt32Max)
              << "layer " << l << " row " << o << ": bound " << bound << ", peak " << peak;
        }
      }
  }
  // No calibration data: falls back to synthetic windows and still yields valid parameters.
  const ModelFile& m = model(Activation::relu);
  EXPECT_EQ(check_quant(m.weights, quantize(m.weights)), "");
}

TEST(FixedMlp, TanhTableIsWithinAboutOneLsbOfQ15) {
  const FixedMlp& n = net(Activation::tanh);
  double worst = 0.0;
  // Every third input of the whole Q3.20 range, plus saturation beyond it.
  for (std::int32_t q = -FixedMlp::kTanhInMax - 5; q <= FixedMlp::kTanhInMax + 5; q += 3) {
    const double exact = std::clamp(
        std::tanh(std::ldexp(static_cast<double>(q), -kTanhInFracBits)) * 32768.0, -32767.0, 32767.0);
    worst = std::max(worst, std::fabs(n.tanh_q15(q) - exact));
    ASSERT_EQ(n.tanh_q15(q), -n.tanh_q15(-q));
  }
  std::printf("tanh table: worst error %.3f LSB of Q15\n", worst);
  EXPECT_LE(worst, 1.25);  // table rounding + interpolation + output rounding
}

TEST(FixedMlp, InitRejectsInvalidModelsNamingTheField) {
  static FixedMlp n;
  ModelFile bad = model(Activation::relu);
  bad.weights.w[1][5] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(n.init(bad), "field 'layer[1].weight[0][5]': non-finite value");
  EXPECT_FALSE(n.initialized());
  bad = model(Activation::relu);
  bad.quant.weight_scale[0][50] *= 1e-3f;  // row 50 is a random row: its L1 norm overflows
  std::string err = n.init(bad);
  EXPECT_EQ(err.rfind("field 'layer[0].weight_scale[50]': too small", 0), 0u) << err;
  bad = model(Activation::relu);
  bad.quant.weight_scale[2][50] *= 1.5f;  // no longer a power-of-two shift
  err = n.init(bad);
  EXPECT_EQ(err.rfind("field 'layer[2].weight_scale[50]': expected 2^-s", 0), 0u) << err;
  EXPECT_EQ(n.init(model(Activation::relu)), "");
  EXPECT_TRUE(n.initialized());
}

TEST(FixedMlp, QuantizeSampleSaturatesAndMapsNaNToTheMean) {
  const FixedMlp& n = net(Activation::relu);
  const Scaler& s = model(Activation::relu).weights.scaler;
  Sample x = s.mean;
  x[0] = std::numeric_limits<float>::quiet_NaN();
  x[1] = 1e30f;
  x[2] = -1e30f;
  x[3] = s.mean[3] + s.std[3];
  std::int16_t q[kChannels];
  SaturationCounts sat;
  n.quantize_sample(x, q, &sat);
  EXPECT_EQ(sat.input, 2u);  // the two +-1e30, not the NaN
  EXPECT_EQ(q[0], 0);
  EXPECT_EQ(q[1], kInputQMax);
  EXPECT_EQ(q[2], -kInputQMax);
  EXPECT_EQ(q[4], 0);
  EXPECT_NEAR(n.dequantize_sample(q)[3], x[3], 2e-3f * s.std[3]);
}

// Layer 0 as the kernel sees it, probed one input at a time (one position, one channel at
// kInputQMax): the int16 weight plus its residual row must stand for the float weight within
// 2^-8 of the weight's LSB, where the int16 weight alone is off by up to 1/2 LSB. Those LSBs are
// coarse (the int32 worst-case budget over 900 inputs), which is what made fixed and float
// differ by up to 2.7 % on nearly still real recordings (docs/results.md B2).
TEST(FixedMlp, Layer0WeightsKeepTheirResidual) {
  for (Activation a : {Activation::relu, Activation::tanh}) {
    const ModelFile& m = model(a);
    const FixedMlp& n = net(a);
    double worst_int16 = 0.0, worst_joined = 0.0;
    for (int position : {0, 77, kWindow - 1}) {
      for (int c = 0; c < kChannels; ++c) {
        std::int16_t q[kChannels] = {};
        q[c] = kInputQMax;
        std::array<std::int32_t, FixedMlp::kAccLen> acc{};
        n.accumulate_position(position, q, acc.data());
        for (int o = 0; o < kHidden; ++o) {
          const double lsb =
              static_cast<double>(m.quant.weight_scale[0][static_cast<std::size_t>(o)]);
          const double w = static_cast<double>(m.weights.w[0][static_cast<std::size_t>(
                               o * kInputs + position * kChannels + c)]) /
                           lsb;
          const double w16 = static_cast<double>(acc[static_cast<std::size_t>(o)]) / kInputQMax;
          const double r =
              static_cast<double>(acc[static_cast<std::size_t>(FixedMlp::kRowLen + o)]) /
              kInputQMax;
          worst_int16 = std::max(worst_int16, std::fabs(w16 - w));
          worst_joined =
              std::max(worst_joined, std::fabs(w16 + std::ldexp(r, -FixedMlp::kResidualBits) - w));
        }
      }
    }
    std::printf("layer 0: worst |weight error| int16 %.4f LSB, with the residual %.5f LSB\n",
                worst_int16, worst_joined);
    EXPECT_GT(worst_int16, 0.3);  // the probe sees real rounding
    EXPECT_LE(worst_joined, std::ldexp(1.0, -FixedMlp::kResidualBits - 1) + 1e-9);
  }
}

// The AVX2 kernel and the portable loop (what aarch64 runs) must agree bit for bit.
TEST(FixedMlp, SimdAndPortableKernelsAgree) {
  std::mt19937_64 gen(99);
  static FixedMlp portable;
  for (Activation a : {Activation::relu, Activation::tanh}) {
    const FixedMlp& n = net(a);
    ASSERT_EQ(portable.init(model(a)), "");
    portable.use_portable_kernels(true);
    for (int trial = 0; trial < 2000; ++trial) {
      std::array<std::int32_t, FixedMlp::kAccLen> acc{};
      const int mode = trial % 4;
      // The int16 weights' sums, then the residuals' (kRowLen on).
      for (int half = 0; half < 2; ++half)
        for (int o = 0; o < kHidden; ++o) {
          const auto r = static_cast<std::int64_t>(gen() % 4000001) - 2000000;
          acc[static_cast<std::size_t>(half * FixedMlp::kRowLen + o)] =
              mode == 0   ? static_cast<std::int32_t>(r)
              : mode == 1 ? static_cast<std::int32_t>(r * 500)
              : mode == 2 ? (gen() % 2 ? 1500000000 : -1500000000)
                          : static_cast<std::int32_t>(r * 50);
        }
      std::int16_t q[kChannels];
      for (auto& v : q) v = static_cast<std::int16_t>(static_cast<int>(gen() % (2 * kInputQMax + 1)) - kInputQMax);
      auto acc2 = acc;
      const int position = static_cast<int>(gen() % kWindow);
      if (mode != 2) {  // real sums stay inside the int32 budget; +-1.5e9 plus a block need not
        n.accumulate_position(position, q, acc.data());
        n.accumulate_position_portable(position, q, acc2.data());
        ASSERT_EQ(acc, acc2) << trial;
      }
      // Layers 1-3 (pmaddwd on AVX2), from wide sums of every size up to the int32 bounds.
      std::array<std::int32_t, FixedMlp::kAccLen> lo{};
      for (int half = 0; half < 2; ++half)
        for (int o = 0; o < kHidden; ++o)
          lo[static_cast<std::size_t>(half * FixedMlp::kRowLen + o)] =
              static_cast<std::int32_t>(gen() % (1u << 20));
      std::int32_t y1[kChannels], y2[kChannels];
      n.finish(acc.data(), lo.data(), y1);
      portable.finish(acc.data(), lo.data(), y2);
      ASSERT_EQ(std::memcmp(y1, y2, sizeof y1), 0) << "trial " << trial;
    }
  }
}

// Single forward pass, fixed vs double, on smooth reference windows.
TEST(FixedMlp, OneStepErrorAgainstDoubleIsSmall) {
  for (Activation a : {Activation::relu, Activation::tanh}) {
    const ModelFile& m = model(a);
    const FixedMlp& n = net(a);
    constexpr int kCount = 200;
    const std::vector<float> win = reference_windows(77, kCount, m.weights.scaler);
    double e2 = 0.0, r2 = 0.0, worst = 0.0;
    for (int w = 0; w < kCount; ++w) {
      const float* si = &win[static_cast<std::size_t>(w) * kInputs];
      std::vector<double> z = to_z(m.weights.scaler, si, kWindow);
      double ref[kChannels];
      forward_reference(m.weights, z.data(), ref);
      std::array<std::int16_t, kInputs> q{};
      for (int p = 0; p < kWindow; ++p) {
        Sample x;
        std::memcpy(x.data(), si + p * kChannels, sizeof x);
        n.quantize_sample(x, &q[static_cast<std::size_t>(p) * kChannels]);
      }
      std::array<std::int32_t, kInputs> wide{};
      for (int i = 0; i < kInputs; ++i) wide[i] = q[i] * (1 << kCarryFracBits);
      std::int32_t out[kChannels];
      n.forward(wide.data(), out);
      for (int c = 0; c < kChannels; ++c) {
        const double e = std::ldexp(out[c], -kCarryFracBits) * static_cast<double>(m.quant.input_scale) - ref[c];
        e2 += e * e;
        r2 += ref[c] * ref[c];
        worst = std::max(worst, std::fabs(e));
      }
    }
    const double rel = std::sqrt(e2 / r2);
    std::printf("%s one step: relative rms error %.3g, worst |error| %.3g z\n",
                a == Activation::relu ? "relu" : "tanh", rel, worst);
    EXPECT_LT(rel, 1e-3);
    EXPECT_LT(worst, 5e-3);
  }
}

struct RolloutStats {
  double rel1 = 0, rel50 = 0, rel_all = 0;  // relative rms error fixed vs double
  double mse_float = 0, mse_fixed = 0;      // against the true continuation [z^2]
  double disc = 0;                          // sum of (fixed - double)^2 [z^2]
  SaturationCounts sat;                     // summed over all runs
};

// The 50-step iterated rollout, fixed vs double, and both against the true continuation, on
// `kCount` reference runs passed through `warp` (SI samples, in place) first.
template <class Warp>
RolloutStats rollout_vs_double(Activation a, std::uint64_t seed, Warp warp) {
  const ModelFile& m = model(a);
  FixedIteratedPredictor p(net(a));
  constexpr int kCount = 100, kLen = kWindow + kHorizon;
  std::vector<float> runs = reference_windows(seed, kCount, m.weights.scaler, kLen);
  std::vector<double> e2(kHorizon, 0.0), r2(kHorizon, 0.0);
  RolloutStats st;
  Prediction out{};
  for (int w = 0; w < kCount; ++w) {
    float* si = &runs[static_cast<std::size_t>(w) * kLen * kChannels];
    warp(si, kLen, m.weights.scaler);
    const std::vector<double> z = to_z(m.weights.scaler, si, kLen);
    std::vector<double> ref(kHorizon * kChannels);
    rollout_reference(m.weights, z.data(), kHorizon, ref.data());
    p.reset();
    for (int k = 0; k < kWindow; ++k) {
      Sample x;
      std::memcpy(x.data(), si + k * kChannels, sizeof x);
      p.push(x);
    }
    EXPECT_TRUE(p.ready());
    p.predict(kHorizon, out);
    const SaturationCounts& s = p.saturation();
    st.sat.input += s.input;
    st.sat.output += s.output;
    for (int l = 0; l < kHiddenLayers; ++l) st.sat.hidden[l] += s.hidden[l];
    for (int j = 0; j < kHorizon; ++j) {
      const Sample zf = normalize(m.weights.scaler, out[j]);
      for (int c = 0; c < kChannels; ++c) {
        const double fl = ref[j * kChannels + c];
        const double truth = z[(kWindow + j) * kChannels + c];
        const double e = static_cast<double>(zf[c]) - fl;
        e2[j] += e * e;
        r2[j] += fl * fl;
        st.disc += e * e;
        st.mse_float += (fl - truth) * (fl - truth);
        st.mse_fixed += (static_cast<double>(zf[c]) - truth) * (static_cast<double>(zf[c]) - truth);
      }
    }
  }
  double all_e = 0.0, all_r = 0.0;
  for (int j = 0; j < kHorizon; ++j) {
    all_e += e2[j];
    all_r += r2[j];
  }
  st.rel_all = std::sqrt(all_e / all_r);
  st.rel1 = std::sqrt(e2[0] / r2[0]);
  st.rel50 = std::sqrt(e2[kHorizon - 1] / r2[kHorizon - 1]);
  std::printf(
      "%s 50-step rollout: relative rms error step 1 %.3g, step 50 %.3g, all %.3g; MSE vs truth "
      "float %.4g fixed %.4g (ratio %.6f); E[(fixed-float)^2] = %.3g of float MSE; %llu clamps\n",
      a == Activation::relu ? "relu" : "tanh", st.rel1, st.rel50, st.rel_all, st.mse_float, st.mse_fixed,
      st.mse_fixed / st.mse_float, st.disc / st.mse_float, static_cast<unsigned long long>(st.sat.total()));
  return st;
}

void no_warp(float*, int, const Scaler&) {}

TEST(FixedIteratedPredictor, RolloutErrorAgainstDoubleIsSmall) {
  for (Activation a : {Activation::relu, Activation::tanh}) {
    const RolloutStats st = rollout_vs_double(a, 78, no_warp);
    // Rounding errors ride the persistence path and add up over the rollout.
    EXPECT_LT(st.rel1, 1e-3);
    EXPECT_LT(st.rel50, 2.5e-2);
    EXPECT_LT(st.rel_all, 1e-2);
    EXPECT_LT(std::fabs(st.mse_fixed / st.mse_float - 1.0), 0.02);  // the brief's criterion
    EXPECT_LT(st.disc / st.mse_float, 1e-4);
    EXPECT_EQ(st.sat.total(), 0u);
  }
}

// Real motion leaves the training range (measured on a mocap recording: |z| 57 against a
// calibration peak of 11, hidden activations 6x the calibrated peak) or barely moves (|z| <
// 0.4). The fixed-point rollout must stay faithful to the float one on both, unclamped.
TEST(FixedIteratedPredictor, FaithfulOutsideTheTrainingRange) {
  const auto scaled = [](double gain) {
    return [gain](float* si, int len, const Scaler& s) {
      for (int k = 0; k < len * kChannels; ++k) {
        const int c = k % kChannels;
        si[k] = s.mean[c] + static_cast<float>(gain) * (si[k] - s.mean[c]);
      }
    };
  };
  // A step of 3 std in the velocities at window position 100, with the acceleration impulse a
  // causal filter would show (40 std), on top of 4x scaled motion.
  const auto step = [&](float* si, int len, const Scaler& s) {
    scaled(4.0)(si, len, s);
    for (int k = 100; k < len; ++k)
      for (int c = 0; c < 3; ++c) {
        si[k * kChannels + c] += 3.0f * s.std[c];
        if (k < 104) si[k * kChannels + 3 + c] += 40.0f * s.std[3 + c];
      }
  };
  for (Activation a : {Activation::relu, Activation::tanh}) {
    for (int w = 0; w < 3; ++w) {
      const RolloutStats st = w == 0   ? rollout_vs_double(a, 79, scaled(8.0))
                              : w == 1 ? rollout_vs_double(a, 80, scaled(0.1))
                                       : rollout_vs_double(a, 81, step);
      EXPECT_LT(std::fabs(st.mse_fixed / st.mse_float - 1.0), 0.02) << w;
      EXPECT_LT(st.disc / st.mse_float, 2e-3) << w;
      EXPECT_LT(st.rel_all, 2e-2) << w;
      EXPECT_EQ(st.sat.total(), 0u) << w;
    }
  }
}

// Forced clamps are counted where they happen and reset() clears them.
TEST(FixedIteratedPredictor, SaturationIsCounted) {
  const ModelFile& base = model(Activation::relu);
  const CalibrationPeaks peaks = calibrate(base.weights);
  // Hidden layer 1's range 1000x too small: its relu units clip on ordinary motion.
  CalibrationPeaks tight = peaks;
  tight.layer_peak[1] *= 1e-3;
  ModelFile hidden{base.weights, quantize_from_peaks(base.weights, tight)};
  // Output biases of 500 sigma: beyond any output range the calibration allows.
  ModelFile output = base;
  for (float& b : output.weights.b[MlpWeights::kLayers - 1]) b = 500.0f;
  output.quant = quantize_from_peaks(output.weights, peaks);
  static FixedMlp nets[2];
  ASSERT_EQ(nets[0].init(hidden), "");
  ASSERT_EQ(nets[1].init(output), "");
  const std::vector<float> run = reference_windows(12, 1, base.weights.scaler, kWindow);
  for (int k = 0; k < 2; ++k) {
    FixedIteratedPredictor p(nets[k]);
    Sample x;
    for (int t = 0; t < kWindow; ++t) {
      std::memcpy(x.data(), &run[static_cast<std::size_t>(t) * kChannels], sizeof x);
      p.push(x);
    }
    EXPECT_EQ(p.saturation().input, 0u);
    Prediction out{};
    p.predict(kHorizon, out);
    const SaturationCounts& s = p.saturation();
    EXPECT_EQ(s.hidden[0], 0u) << k;
    EXPECT_EQ(s.hidden[1] > 0, k == 0) << k;
    EXPECT_EQ(s.hidden[2], 0u) << k;
    EXPECT_EQ(s.output, k == 1 ? static_cast<std::uint64_t>(kHorizon) * kChannels : 0u) << k;
    x[0] = 1e30f;
    p.push(x);
    EXPECT_EQ(p.saturation().input, 1u);
    p.reset();
    EXPECT_EQ(p.saturation().total(), 0u);
  }
}

void expect_carry_equals_plain(const FixedMlp& n, const Scaler& s, std::uint64_t seed, int ticks) {
  constexpr int kDense = 25;
  FixedIteratedPredictor carry(n, FixedIteratedPredictor::Mode::carry);
  FixedIteratedPredictor plain(n, FixedIteratedPredictor::Mode::plain);
  EXPECT_STREQ(carry.name(), "mlp-fixed");
  EXPECT_STREQ(plain.name(), "mlp-fixed-plain");
  const std::vector<float> run = reference_windows(seed, 1, s, ticks);
  Prediction a{}, b{};
  int compared = 0, moving = 0, since_ready = 0, longest = 0;
  for (int t = 0; t < ticks; ++t) {
    if (t == ticks - 200) {  // a reset must forget everything, including the carried sums
      carry.reset();
      plain.reset();
    }
    Sample x;
    std::memcpy(x.data(), &run[static_cast<std::size_t>(t) * kChannels], sizeof x);
    carry.push(x);
    plain.push(x);
    ASSERT_EQ(carry.ready(), plain.ready());
    if (!carry.ready()) {
      since_ready = 0;
      continue;
    }
    // The carried sums advance on every push; the (expensive) plain rollout is compared on
    // every tick for a while after each (re)fill and on every 10th tick after that, so drift
    // anywhere in the run would still show (the carried state is never re-synchronised).
    ++since_ready;
    longest = std::max(longest, since_ready);
    if (since_ready > kDense && t % 10 != 0) continue;
    const int horizon = t % 97 == 0 ? kMaxHorizon : kHorizon;
    carry.predict(horizon, a);
    plain.predict(horizon, b);
    ASSERT_EQ(std::memcmp(carry.rollout_q(), plain.rollout_q(),
                          sizeof(std::int32_t) * static_cast<std::size_t>(horizon) * kChannels),
              0)
        << "tick " << t;
    for (int j = 0; j < horizon; ++j) ASSERT_EQ(a[j], b[j]) << "tick " << t << " step " << j;
    ++compared;
    // Guard against a vacuous comparison: the rollouts must vary and not sit at the rails.
    const std::int32_t* r = carry.rollout_q();
    if (r[0] != r[(horizon - 1) * kChannels] && std::abs(r[0]) < (kInputQMax << kCarryFracBits)) ++moving;
  }
  EXPECT_GE(longest, 1000);  // ready ticks in one run of carried state, never re-synchronised
  EXPECT_GE(compared, 2 * kDense + (longest - kDense) / 10 - 3);
  EXPECT_GT(moving, compared / 2);
}

TEST(FixedIteratedPredictor, CarryEqualsPlainBitForBitOnReferenceWeights) {
  expect_carry_equals_plain(net(Activation::relu), model(Activation::relu).weights.scaler, 5, 1350);
  expect_carry_equals_plain(net(Activation::tanh), model(Activation::tanh).weights.scaler, 6, 1350);
}

TEST(FixedIteratedPredictor, CarryEqualsPlainBitForBitOnRandomWeights) {
  expect_carry_equals_plain(net(Activation::tanh, false), model(Activation::tanh, false).weights.scaler,
                            7, 1350);
}

TEST(FixedIteratedPredictor, ReadyOnlyAfterAFullWindow) {
  FixedIteratedPredictor p(net(Activation::relu));
  const Sample x = model(Activation::relu).weights.scaler.mean;
  for (int k = 0; k < kWindow; ++k) {
    EXPECT_FALSE(p.ready()) << k;
    p.push(x);
  }
  EXPECT_TRUE(p.ready());
  p.reset();
  EXPECT_FALSE(p.ready());
}

TEST(FixedIteratedPredictor, NoHeapAllocationPerTick) {
  for (auto mode : {FixedIteratedPredictor::Mode::carry, FixedIteratedPredictor::Mode::plain}) {
    const bool carry = mode == FixedIteratedPredictor::Mode::carry;
    // tests/estimator/test_alloc.cpp runs the 10,000 ticks (both modes, and counts
    // malloc too); this one keeps the check next to the code at a cost CI under qemu affords.
    const int ticks = carry ? 500 : 20;
    auto p = std::make_unique<FixedIteratedPredictor>(net(Activation::tanh), mode);
    const std::vector<float> run =
        reference_windows(9, 1, model(Activation::tanh).weights.scaler, ticks + kWindow);
    Prediction out{};
    Sample x;
    for (int t = 0; t < kWindow; ++t) {
      std::memcpy(x.data(), &run[static_cast<std::size_t>(t) * kChannels], sizeof x);
      p->push(x);
    }
    tandem::testing::CountAllocations counter;
    const auto t0 = std::chrono::steady_clock::now();
    for (int t = kWindow; t < kWindow + ticks; ++t) {
      std::memcpy(x.data(), &run[static_cast<std::size_t>(t) * kChannels], sizeof x);
      p->push(x);
      p->predict(kHorizon, out);
    }
    const auto t1 = std::chrono::steady_clock::now();
    tandem::testing::count_allocations_on_this_thread(false);
    EXPECT_EQ(counter.count(), 0) << p->name();
    std::printf("%s: %.1f us per tick (push + 50-step predict), %d ticks, 0 allocations\n",
                p->name(), std::chrono::duration<double, std::micro>(t1 - t0).count() / ticks, ticks);
  }
}

}  // namespace
}  // namespace tandem::est
