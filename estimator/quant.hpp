#pragma once
// Fixed-point parameters of the integer MLP (mlp_fixed.hpp) and the start-up code that derives
// them from float weights. Scheme (symmetric, zero point 0 everywhere), model format v2:
//   - window / output: int16 z-scores, q = round(z / input_scale), |q| <= kInputQMax, with a
//     range of at least +-kMinInputRangeZ: real motion reaches z-scores far beyond the
//     training set's (measured: |z| 73 on a mocap recording against +-14 in format v1);
//   - layer 0: int16 weights with one scale per output row, chosen so that the worst case
//     sum_i |w_q| * kInputQMax + |b_q| fits an int32: its sums are exact in any order and
//     may be carried from tick to tick; the runtime adds what rounding took from each weight
//     as a second int16 row of 2^-7 LSB (FixedMlp::kResidualBits; derived from the floats and
//     scales, not stored), whose worst-case sum fits an int32 by construction;
//   - hidden layers: int32 activations (relu: hidden_scale from a calibration pass with
//     kHiddenHeadroom, so both tiny and out-of-distribution motion keep ~2^-23 relative
//     resolution; tanh: Q15 in an int32, the tanh LUT input a Q3.20);
//   - layers 1-3: int16 weights; an activation h (|h| < 2^30) enters as h = hi * 2^15 + lo,
//     two int16 halves with an int32 sum each (worst case sum_i |w_q| * 2^15 fits an int32),
//     joined with the bias in int64; per-row weight scales make the requantization a pure
//     rounding right shift: in_scale * weight_scale / out_scale = 2^-shift exactly (checked
//     at load; the output layer's shift is at least kCarryFracBits);
//   - layer 0 requantization: the sum with kCarryFracBits + kResidualBits extra fraction bits
//     (< 2^46 + 2^40) times a 16-bit multiplier (with the rounding constant < 2^63) and a
//     rounding shift.
// Every clamp (input, hidden, output) is a saturation the runtime counts (SaturationCounts).
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "estimator/mlp_weights.hpp"

namespace tandem::est {

inline constexpr int kQMax = 32767;       // weights: |q| <= kQMax
inline constexpr int kInputQMax = 32767;  // window and output samples: |q| <= kInputQMax
inline constexpr std::int64_t kHiddenQMax = (std::int64_t{1} << 30) - 1;  // int32 hidden activations
inline constexpr int kCarryFracBits = 8;  // fraction bits of carried predictions (mlp_fixed.hpp)
inline constexpr double kMinInputRangeZ = 128.0;  // input / output range at least +-128 sigma
inline constexpr double kInputHeadroom = 4.0;    // ... and at least 4x the calibration peak
inline constexpr double kHiddenHeadroom = 256.0;  // relu range: 256x the calibration peak
inline constexpr int kTanhInFracBits = 20;  // tanh LUT input: Q3.20 in an int32, |x| < 8
inline constexpr float kTanhOutScale = 1.0f / 32768.0f;  // tanh output is Q15

struct QuantParams {
  float input_scale = 0.0f;                         // z-score per LSB of window and output
  std::array<float, kHiddenLayers> hidden_scale{};  // per LSB of hidden layer l's output
  std::array<std::vector<float>, MlpWeights::kLayers> weight_scale;  // per output row
};

// Round half away from zero, saturating to +-qmax: the one rounding rule used everywhere so
// the quantizer, the loader's checks and the runtime agree bit for bit.
std::int64_t round_saturate(double v, std::int64_t qmax);

// The value per LSB of layer l's int16 input.
double layer_input_scale(const QuantParams& q, int layer);
// The largest |q| of layer l's input (for layers >= 1: of one int16 half).
std::int64_t layer_input_qmax(int layer);
// The scale of the value the requantization of layer l produces: for tanh hidden layers the
// LUT input (2^-kTanhInFracBits), for relu hidden layers hidden_scale[l], for the output layer
// input_scale.
double layer_requant_scale(const QuantParams& q, Activation act, int layer);

// Integer weight and bias of row o of layer l (weights: kSizes[l] values).
std::int16_t weight_q(const MlpWeights& w, const QuantParams& q, int layer, int index);
std::int64_t bias_q(const MlpWeights& w, const QuantParams& q, int layer, int row);
// Worst case |accumulator| of row o over every input within range (int32 for layer 0).
std::int64_t accumulator_bound(const MlpWeights& w, const QuantParams& q, int layer, int row);
// Layers >= 1: the right shift s with in_scale * weight_scale / out_scale = 2^-s, or -1 when
// the stored scale is not such a power of two (within float rounding) or s is outside 0..62.
int row_shift(const MlpWeights& w, const QuantParams& q, int layer, int row);

// What a calibration pass measured: the largest |z| of the windows and of the float rollouts'
// outputs, and the largest post-activation value of each hidden layer.
struct CalibrationPeaks {
  double z_peak = 0.0;
  std::array<double, MlpWeights::kLayers> layer_peak{};  // hidden layers, then the output
};
CalibrationPeaks calibrate(const MlpWeights& w, std::span<const float> calibration_si = {});
// The ranges (with the headroom constants above) and every per-row scale from measured peaks.
QuantParams quantize_from_peaks(const MlpWeights& w, const CalibrationPeaks& peaks);

// "" when `q` fits `w` (sizes, finite positive scales, tanh hidden_scale == kTanhOutScale,
// no layer-0 int32 overflow, layer-0 multipliers representable, power-of-two shifts after);
// otherwise
// "field '<name>': <what>" naming the first offending field.
std::string check_quant(const MlpWeights& w, const QuantParams& q);

// Derive QuantParams from float weights. `calibration_si` holds whole windows in SI units,
// kInputs floats each (position-major); the float rollout of each window (kHorizon steps)
// sets the input and relu ranges, with headroom. Empty: synthetic smooth windows from
// reference_model.hpp are used. quantize_from_peaks(w, calibrate(w, calibration_si)).
// Start-up / tooling code: allocates.
QuantParams quantize(const MlpWeights& w, std::span<const float> calibration_si = {});

}  // namespace tandem::est
