#pragma once
// Fixed-point parameters of the integer MLP (mlp_fixed.hpp) and the start-up code that derives
// them from float weights. Scheme (symmetric, zero point 0 everywhere):
//   - window / output: int16 z-scores, q = round(z / input_scale), |q| <= kInputQMax;
//   - hidden layers: int16, relu layers with a calibrated hidden_scale, tanh layers Q15
//     (the tanh input stays a Q3.20 int32: a 16-bit input would cost 8x the resolution);
//   - weights: int16 with one scale per output row, chosen per row so that the worst case
//     sum_i |w_q| * qmax_in + |b_q| fits an int32: no accumulator can overflow for any input,
//     so integer sums are exact and may be carried from tick to tick in any order;
//   - requantization: int64 product with a 31-bit multiplier and a rounding shift.
// The input range uses fewer bits than int16 on purpose: every input bit given up is a bit of
// layer-0 weight precision gained under that overflow bound (900 inputs).
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "estimator/mlp_weights.hpp"

namespace tandem::est {

inline constexpr int kQMax = 32767;       // hidden activations and weights: |q| <= kQMax
inline constexpr int kInputQMax = 8191;   // window and output samples: |q| <= kInputQMax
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
// The largest |q| of layer l's input.
int layer_input_qmax(int layer);
// The scale of the value the requantization of layer l produces: for tanh hidden layers the
// LUT input (2^-kTanhInFracBits), for relu hidden layers hidden_scale[l], for the output layer
// input_scale.
double layer_requant_scale(const QuantParams& q, Activation act, int layer);

// Integer weight and bias of row o of layer l (weights: kSizes[l] values).
std::int16_t weight_q(const MlpWeights& w, const QuantParams& q, int layer, int index);
std::int64_t bias_q(const MlpWeights& w, const QuantParams& q, int layer, int row);
// Worst case |accumulator| of row o over every int16 input within range.
std::int64_t accumulator_bound(const MlpWeights& w, const QuantParams& q, int layer, int row);

// "" when `q` fits `w` (sizes, finite positive scales, tanh hidden_scale == kTanhOutScale,
// no int32 overflow, requantization multipliers representable); otherwise
// "field '<name>': <what>" naming the first offending field.
std::string check_quant(const MlpWeights& w, const QuantParams& q);

// Derive QuantParams from float weights. `calibration_si` holds whole windows in SI units,
// kInputs floats each (position-major); the float rollout of each window (kHorizon steps)
// sets the input and relu ranges, with headroom. Empty: synthetic smooth windows from
// reference_model.hpp are used. Start-up / tooling code: allocates.
QuantParams quantize(const MlpWeights& w, std::span<const float> calibration_si = {});

}  // namespace tandem::est
