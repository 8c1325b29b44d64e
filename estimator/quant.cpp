#include "estimator/quant.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "estimator/reference_model.hpp"
#include "estimator/scaler.hpp"

namespace tandem::est {
namespace {

constexpr std::int64_t kAccMax = std::numeric_limits<std::int32_t>::max();
constexpr int kLayers = MlpWeights::kLayers;
constexpr auto kSizes = MlpWeights::kSizes;
// Requantization multipliers are m * 2^-shift with a 31-bit m; shifts of 1..62 keep the int64
// product and the rounding constant in range.
constexpr double kMinMultiplier = 0x1.0p-31;
constexpr double kMaxMultiplier = 0x1.0p30;
constexpr std::uint64_t kDefaultCalibrationSeed = 0x7a11b4a7e5ULL;
constexpr int kDefaultCalibrationWindows = 32;

std::string field(const std::string& name, const std::string& what) {
  return "field '" + name + "': " + what;
}
std::string layer_field(int l, const char* what) {
  return "layer[" + std::to_string(l) + "]." + what;
}
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}
// Scales are float; the explicit widening keeps clang's -Wdouble-promotion quiet.
std::string num(float v) { return num(static_cast<double>(v)); }
bool finite_positive(float v) { return std::isfinite(v) && v > 0.0f; }

double multiplier(const MlpWeights& w, const QuantParams& q, int l, int o) {
  return layer_input_scale(q, l) * static_cast<double>(q.weight_scale[l][o]) /
         layer_requant_scale(q, w.activation, l);
}

double row_peak(const MlpWeights& w, int l, int o) {
  const int in = kSizes[l];
  const float* row = &w.w[l][static_cast<std::size_t>(o) * in];
  double peak = 0.0;
  for (int i = 0; i < in; ++i) peak = std::max(peak, std::fabs(static_cast<double>(row[i])));
  return peak;
}

// Layer 0: the smallest per-row scale that keeps the worst-case accumulator inside int32 (see
// quant.hpp), never finer than what int16 storage can hold. Layers >= 1: the finest scale of
// the form 2^-s * out_scale / in_scale that still holds the row's largest weight in int16.
float row_scale(const MlpWeights& w, const QuantParams& q, int l, int o) {
  const int in = kSizes[l];
  const double in_scale = layer_input_scale(q, l);
  const double out_scale = layer_requant_scale(q, w.activation, l);
  const double peak = row_peak(w, l, o);
  const float* row = &w.w[l][static_cast<std::size_t>(o) * in];
  double l1 = 0.0;
  for (int i = 0; i < in; ++i) l1 += std::fabs(static_cast<double>(row[i]));
  const double xmax = static_cast<double>(layer_input_qmax(l));
  // Rounding may add half an LSB per weight (and to the bias): reserve that slack up front.
  const double budget = static_cast<double>(kAccMax) - 0.5 * in * xmax - 1.0;
  if (l > 0) {
    const double ratio = out_scale / in_scale;
    const double room = std::min(peak == 0.0 ? 1e300 : kQMax * ratio / peak,
                                 l1 == 0.0 ? 1e300 : budget * ratio / (l1 * xmax));
    const int s = std::clamp(static_cast<int>(std::floor(std::log2(room))), 0, 62);
    return static_cast<float>(std::ldexp(ratio, -s));
  }
  const double bias = std::fabs(static_cast<double>(w.b[l][o]));
  if (l1 == 0.0 && bias == 0.0) return static_cast<float>(out_scale / in_scale);
  return static_cast<float>(std::max(peak / kQMax, (l1 * xmax + bias / in_scale) / budget));
}

// The scale a row's weights are quantized with: the stored one for layer 0, the exact power of
// two it stands for after (the stored float only carries the shift).
double effective_weight_scale(const MlpWeights& w, const QuantParams& q, int l, int o) {
  if (l == 0) return static_cast<double>(q.weight_scale[l][o]);
  const int s = row_shift(w, q, l, o);
  return std::ldexp(layer_requant_scale(q, w.activation, l) / layer_input_scale(q, l), -std::max(s, 0));
}

}  // namespace

std::int64_t round_saturate(double v, std::int64_t qmax) {
  const double lim = static_cast<double>(qmax);
  if (!(v < lim)) return qmax;  // also NaN: callers validate finiteness first
  if (!(v > -lim)) return -qmax;
  return static_cast<std::int64_t>(std::round(v));
}

double layer_input_scale(const QuantParams& q, int layer) {
  return static_cast<double>(layer == 0 ? q.input_scale : q.hidden_scale[layer - 1]);
}

std::int64_t layer_input_qmax(int layer) { return layer == 0 ? kInputQMax : 32768; }

int row_shift(const MlpWeights& w, const QuantParams& q, int layer, int row) {
  const double r = layer_input_scale(q, layer) * static_cast<double>(q.weight_scale[layer][row]) /
                   layer_requant_scale(q, w.activation, layer);
  if (!(r > 0.0) || !std::isfinite(r)) return -1;
  const double s = -std::log2(r);
  const double k = std::round(s);
  // The stored float is the exact power of two rounded to 24 bits: allow that, nothing more.
  if (std::fabs(s - k) > 1e-6 || k < 0.0 || k > 62.0) return -1;
  return static_cast<int>(k);
}

double layer_requant_scale(const QuantParams& q, Activation act, int layer) {
  if (layer == kLayers - 1) return static_cast<double>(q.input_scale);
  if (act == Activation::tanh) return std::ldexp(1.0, -kTanhInFracBits);
  return static_cast<double>(q.hidden_scale[layer]);
}

std::int16_t weight_q(const MlpWeights& w, const QuantParams& q, int layer, int index) {
  const int o = index / kSizes[layer];
  const double v = static_cast<double>(w.w[layer][index]) / effective_weight_scale(w, q, layer, o);
  return static_cast<std::int16_t>(round_saturate(v, kQMax));
}

std::int64_t bias_q(const MlpWeights& w, const QuantParams& q, int layer, int row) {
  const double acc_scale = layer_input_scale(q, layer) * effective_weight_scale(w, q, layer, row);
  // Layer 0: 2^40 is far outside int32 yet safe to sum in int64, check_quant() reports it as
  // overflow. Layers >= 1 accumulate in int64: 2^60 leaves room for 100 * 2^46 of products.
  return round_saturate(static_cast<double>(w.b[layer][row]) / acc_scale,
                        std::int64_t{1} << (layer == 0 ? 40 : 60));
}

std::int64_t accumulator_bound(const MlpWeights& w, const QuantParams& q, int layer, int row) {
  const int in = kSizes[layer];
  std::int64_t l1 = 0;
  for (int i = 0; i < in; ++i) {
    const std::int64_t v = weight_q(w, q, layer, row * in + i);
    l1 += v < 0 ? -v : v;
  }
  const std::int64_t b = bias_q(w, q, layer, row);
  // Layers >= 1 add the bias in int64 after joining the two int16 halves' sums.
  return l1 * layer_input_qmax(layer) + (layer > 0 ? 0 : b < 0 ? -b : b);
}

std::string check_quant(const MlpWeights& w, const QuantParams& q) {
  for (int l = 0; l < kLayers; ++l) {
    const auto out = static_cast<std::size_t>(kSizes[l + 1]);
    if (w.w[l].size() != out * static_cast<std::size_t>(kSizes[l]))
      return field(layer_field(l, "weight"), "expected " + std::to_string(out * kSizes[l]) +
                                                 " values, got " + std::to_string(w.w[l].size()));
    if (w.b[l].size() != out)
      return field(layer_field(l, "bias"), "expected " + std::to_string(out) + " values, got " +
                                               std::to_string(w.b[l].size()));
    if (q.weight_scale[l].size() != out)
      return field(layer_field(l, "weight_scale"), "expected " + std::to_string(out) +
                                                       " values, got " +
                                                       std::to_string(q.weight_scale[l].size()));
  }
  if (!finite_positive(q.input_scale))
    return field("quant.input_scale", "expected a finite value > 0, got " + num(q.input_scale));
  for (int l = 0; l < kHiddenLayers; ++l) {
    const std::string name = "quant.hidden_scale[" + std::to_string(l) + "]";
    const float s = q.hidden_scale[l];
    if (!finite_positive(s)) return field(name, "expected a finite value > 0, got " + num(s));
    if (w.activation == Activation::tanh && s != kTanhOutScale)
      return field(name, "tanh layers output Q15, expected " + num(kTanhOutScale) +
                             " (2^-15), got " + num(s));
  }
  for (int l = 0; l < kLayers; ++l)
    for (int o = 0; o < kSizes[l + 1]; ++o) {
      const std::string name = layer_field(l, "weight_scale[") + std::to_string(o) + "]";
      const float s = q.weight_scale[l][o];
      if (!finite_positive(s)) return field(name, "expected a finite value > 0, got " + num(s));
      if (l > 0) {
        const int min_shift = l == kLayers - 1 ? kCarryFracBits : 0;
        const int shift = row_shift(w, q, l, o);
        if (shift < min_shift)
          return field(name, "expected 2^-s * out_scale / in_scale with s in " +
                                 std::to_string(min_shift) + "..62 (format v2 requantizes layers "
                                 ">= 1 by a shift), got " + num(s));
      }
      const std::int64_t bound = accumulator_bound(w, q, l, o);
      if (bound > kAccMax)
        return field(name, "too small: worst-case int32 accumulator " + std::to_string(bound) +
                               " exceeds " + std::to_string(kAccMax));
      if (l > 0) continue;
      const double m = multiplier(w, q, l, o);
      if (!(m >= kMinMultiplier && m < kMaxMultiplier))
        return field(name, "requantization multiplier " + num(m) + " outside [2^-31, 2^30)");
    }
  return {};
}

CalibrationPeaks calibrate(const MlpWeights& w, std::span<const float> calibration_si) {
  std::vector<float> fallback;
  if (calibration_si.size() < static_cast<std::size_t>(kInputs)) {
    fallback = reference_windows(kDefaultCalibrationSeed, kDefaultCalibrationWindows, w.scaler);
    calibration_si = fallback;
  }
  CalibrationPeaks p;
  std::vector<float> zf(kInputs);
  std::vector<double> z(kInputs), rollout(static_cast<std::size_t>(kHorizon) * kChannels);
  const std::size_t windows = calibration_si.size() / kInputs;
  for (std::size_t n = 0; n < windows; ++n) {
    std::copy_n(calibration_si.begin() + static_cast<std::ptrdiff_t>(n * kInputs), kInputs,
                zf.begin());
    normalize_rows(w.scaler, zf.data(), kWindow);
    for (int i = 0; i < kInputs; ++i) {
      z[i] = static_cast<double>(zf[i]);
      if (std::isfinite(z[i])) p.z_peak = std::max(p.z_peak, std::fabs(z[i]));
    }
    rollout_reference(w, z.data(), kHorizon, rollout.data(), &p.layer_peak);
  }
  return p;
}

QuantParams quantize_from_peaks(const MlpWeights& w, const CalibrationPeaks& peaks) {
  QuantParams q;
  const double z_range = std::max({kMinInputRangeZ, kInputHeadroom * peaks.z_peak,
                                   kInputHeadroom * peaks.layer_peak[kLayers - 1]});
  q.input_scale = static_cast<float>(z_range / kInputQMax);
  for (int l = 0; l < kHiddenLayers; ++l)
    q.hidden_scale[l] = w.activation == Activation::tanh
                            ? kTanhOutScale
                            : static_cast<float>(std::max(kHiddenHeadroom * peaks.layer_peak[l], 1e-6) /
                                                 static_cast<double>(kHiddenQMax));
  for (int l = 0; l < kLayers; ++l) {
    q.weight_scale[l].assign(static_cast<std::size_t>(kSizes[l + 1]), 1.0f);
    for (int o = 0; o < kSizes[l + 1]; ++o) {
      float s = row_scale(w, q, l, o);
      q.weight_scale[l][o] = s;
      // The estimate above is conservative; this only guards against float rounding of s.
      for (int k = 0; k < 64 && accumulator_bound(w, q, l, o) > kAccMax; ++k) {
        s *= l == 0 ? 1.0001f : 2.0f;  // layers >= 1: the next power of two
        q.weight_scale[l][o] = s;
      }
    }
  }
  return q;
}

QuantParams quantize(const MlpWeights& w, std::span<const float> calibration_si) {
  return quantize_from_peaks(w, calibrate(w, calibration_si));
}

}  // namespace tandem::est
