#pragma once
// Integer-only MLP (900 -> 100 -> 100 -> 100 -> 6) and its iterated predictor. The number
// format is described in quant.hpp: int16 window and weights, int32 layer-0 sums that provably
// cannot overflow, int32 hidden activations with int64 sums after, requantization by a 31-bit
// multiplier (layer 0) or a rounding shift (after), tanh by a 1025-entry Q15 table with
// linear interpolation. Because integer sums are exact, the iterated predictor can carry layer
// 0's contribution of measured samples from tick to tick and still produce bit for bit the
// plain rollout. Every clamp is counted (SaturationCounts), so a log shows when a motion left
// the fixed-point range.
#include <array>
#include <cstdint>
#include <string>

#include "estimator/model_file.hpp"
#include "estimator/predictor.hpp"
#include "estimator/types.hpp"

namespace tandem::est {

// How often each stage clamped a value since the predictor's reset(): window samples whose
// z-score was outside +-input range (per channel), hidden relu activations at the int32 limit
// (tanh layers clamp their table input at +-8 where tanh already rounds to +-1 in Q15: not
// counted), predicted samples at the int16 output limit. All zero within the calibrated range.
struct SaturationCounts {
  std::uint64_t input = 0;
  std::array<std::uint64_t, kHiddenLayers> hidden{};
  std::uint64_t output = 0;
  std::uint64_t total() const {
    std::uint64_t t = input + output;
    for (std::uint64_t h : hidden) t += h;
    return t;
  }
};

// ~420 KB: place it in static storage (or allocate it once at start-up), never on the stack.
// Layer 0's kernel uses AVX2 (pmaddwd) when compiled for it and a portable loop otherwise;
// both give the same bits. Layers 1-3 are portable int64 loops the compiler vectorizes.
class FixedMlp {
 public:
  // Layer 0's int16 weights are coarse: the int32 budget over 900 inputs at the +-128 sigma
  // range leaves most of them a few bits (float vs fixed differed by +2.3 % of MSE on a real
  // recording). Each weight therefore also has a residual row, round((w / scale - w_q) *
  // 2^kResidualBits), |r| <= 2^(kResidualBits - 1): its worst-case sum, 900 * 64 * 32767, fits
  // an int32 too, so both halves stay exact in any order and can be carried. An accumulator
  // holds kRowLen sums of the int16 weights, then kRowLen of the residuals (padded to a
  // multiple of 8 outputs so the SIMD kernel needs no tail): kAccLen int32 for
  // accumulate_position() / finish().
  static constexpr int kResidualBits = 7;
  static constexpr int kRowLen = 104;
  static constexpr int kAccLen = 2 * kRowLen;
  static constexpr int kTanhStepBits = 7;  // table step 2^-7: interpolation error < 0.2 LSB
  // Predicted samples are carried with kCarryFracBits (quant.hpp) fraction bits: their
  // rounding, fed back 50 times, dominated the error on small real motion (measured: 0.7 % of
  // the float MSE on a recording with |z| < 0.4, against 0.05 % for the measured window's).
  // layer 0: the sum with 8 + kResidualBits fraction bits is < 2^46 + 2^40; its product with a
  // multiplier < 2^16, plus the rounding constant (<= 2^60), < 2^63
  static constexpr int kMultiplierBits = 16;
  static constexpr std::int32_t kTanhInMax = (8 << kTanhInFracBits) - 1;
  static constexpr int kTanhTableSize = (8 << kTanhStepBits) + 1;

  // Start-up: validates `m` exactly like the model loader, then derives integer weights,
  // biases and multipliers. Returns "" or "field '<name>': <what>"; on error the object is
  // left unusable (initialized() == false).
  std::string init(const ModelFile& m);
  bool initialized() const { return initialized_; }
  Activation activation() const { return activation_; }
  // Every weight, bias and table read into the cache (see Predictor::prefetch).
  void prefetch() const;

  // SI sample -> int16 z-scores (saturating at +-kInputQMax, counted in sat->input when sat
  // is set; NaN becomes 0, i.e. the mean).
  void quantize_sample(const Sample& x, std::int16_t* q, SaturationCounts* sat = nullptr) const;
  Sample dequantize_sample(const std::int16_t* q) const;

  // acc[0..kAccLen) += (layer-0 block of window `position`) * q[0..kChannels); the padding
  // outputs stay 0.
  void accumulate_position(int position, const std::int16_t* q, std::int32_t* acc) const;
  // A wide sample (int16 value * 2^kCarryFracBits + fraction, |x| <= kInputQMax * 2^8) at
  // window `position`: the integer part into acc, the fraction into acc_lo (its first kRowLen
  // sums: the residual rows' 2^-7 correction of a sub-LSB fraction is left out).
  void accumulate_wide(int position, const std::int32_t* x, std::int32_t* acc, std::int32_t* acc_lo) const;
  // From layer 0's bias-free sums over all positions to the wide output sample; clamps are
  // counted in *sat when set.
  void finish(const std::int32_t* acc, const std::int32_t* acc_lo, std::int32_t* out,
              SaturationCounts* sat = nullptr) const;
  // accumulate_position() without SIMD: what non-AVX2 targets run; tests check both agree.
  void accumulate_position_portable(int position, const std::int16_t* q, std::int32_t* acc) const;
  // Tests: run finish(), forward() and accumulate_wide() on the portable kernels (what
  // non-AVX2 targets run) to check they give the same bits as the AVX2 ones.
  void use_portable_kernels(bool on) { portable_ = on; }
  // Plain forward pass of a whole wide window (kInputs, position-major).
  void forward(const std::int32_t* window, std::int32_t* out, SaturationCounts* sat = nullptr) const;
  Sample dequantize_wide(const std::int32_t* q) const;

  // The activation table on its own (Q3.20 in, saturating at +-kTanhInMax; Q15 out).
  std::int16_t tanh_q15(std::int32_t q20) const;

 private:
  // Layer 0's requantization, round(acc * multiplier / 2^shift) (round half up): the int64
  // product (|p| < 2^62) plus the rounding constant never overflows.
  struct Requant {
    std::int32_t multiplier = 0;  // in [2^15, 2^16); 0 for padding rows
    int shift = 1;                // 1..62
    void set(double multiplier_real);  // the real multiplier of the int16-unit sum
    std::int64_t apply(std::int64_t acc) const {
      const std::int64_t p = static_cast<std::int64_t>(acc) * multiplier;
      return (p + (std::int64_t{1} << (shift - 1))) >> shift;
    }
  };
  template <bool kSimd, int kRows>  // kRows: kAccLen, or kRowLen (the int16 weights only)
  void accumulate_impl(int position, const std::int16_t* q, std::int32_t* acc) const;
  // Clamp and activate one hidden value (the requantized sum) of layer l.
  std::int32_t activate(std::int64_t v, int layer, SaturationCounts* sat) const;

  bool initialized_ = false;
  bool portable_ = false;
  Activation activation_ = Activation::relu;
  Scaler scaler_{};
  float input_scale_ = 1.0f;
  // Layer 0 is stored by window position, then channel pair, then output, then the pair
  // ([k][c/2][o][c%2]): one position is one contiguous block, and a pair of channels times a
  // broadcast pair of inputs is one multiply-add of int16 pairs into int32 (x86 pmaddwd).
  static constexpr int kPairs = kChannels / 2;
  std::array<std::int16_t, kWindow * kPairs * kAccLen * 2> w0_{};
  std::array<std::int32_t, kRowLen> b0_{};
  std::array<Requant, kHidden> rq0_{};
  // Layers 1-2 and the output layer in blocks of 8 outputs, [o/8][i/2][o%8][i%2], so 8
  // outputs times one broadcast input pair is one pmaddwd; int64 biases and right shifts.
  static constexpr int kBlockLen = (kHidden / 2) * 16;
  std::array<std::array<std::int16_t, kRowLen / 8 * kBlockLen>, kHiddenLayers - 1> wh_{};
  std::array<std::array<std::int64_t, kRowLen>, kHiddenLayers - 1> bh_{};
  std::array<std::array<std::uint8_t, kHidden>, kHiddenLayers - 1> shift_h_{};
  std::array<std::int16_t, kBlockLen> w_out_{};
  std::array<std::int64_t, 8> b_out_{};
  std::array<std::uint8_t, kChannels> shift_out_{};
  std::array<std::int16_t, kTanhTableSize> tanh_table_{};
};

// The paper's iterated rollout in integer arithmetic. `carry` (the default) keeps, for each of
// the last kWindow start times, the running layer-0 sum of the measured samples, so a tick
// costs one 150 x 600 update on push plus the predicted samples and layers 1-3 per step;
// `plain` recomputes 50 full forward passes and exists to prove the two are equal.
// ~135 KB of state: static storage or one start-up allocation. `net` must outlive it.
class FixedIteratedPredictor final : public Predictor {
 public:
  enum class Mode : std::uint8_t { carry, plain };
  explicit FixedIteratedPredictor(const FixedMlp& net, Mode mode = Mode::carry);

  const char* name() const override;
  void reset() override;
  void push(const Sample& x) override;
  bool ready() const override { return count_ == kWindow; }
  void predict(int horizon, Prediction& out) override;
  void prefetch() const override;

  // The wide rollout of the last predict() (step j at [j * kChannels]); for tests.
  const std::int32_t* rollout_q() const { return &roll_[kInputs]; }
  // Clamps since reset(): what the app logs to see a motion leave the fixed-point range.
  const SaturationCounts& saturation() const { return sat_; }

 private:
  const FixedMlp& net_;
  Mode mode_;
  std::array<std::int16_t, 2 * kInputs> ring_{};  // every sample twice: contiguous window
  int head_ = 0;                                  // slot of the oldest sample
  int count_ = 0;
  // partial_[s] = sum over the measured samples since start time a (a mod kWindow == s) of
  // W_{t - a} x(t); slot `head_` holds the sum of the current full window.
  std::array<std::int32_t, kWindow * FixedMlp::kAccLen> partial_{};
  std::array<std::int32_t, kInputs + kMaxHorizon * kChannels> roll_{};  // wide samples
  SaturationCounts sat_{};
};

}  // namespace tandem::est
