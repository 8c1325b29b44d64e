#pragma once
// Integer-only MLP (900 -> 100 -> 100 -> 100 -> 6) and its iterated predictor. The number
// format is described in quant.hpp: int16 activations and weights, int32 accumulators that
// provably cannot overflow, requantization by a 31-bit multiplier and a rounding shift, tanh
// by a 1025-entry Q15 table with linear interpolation. Because integer sums are exact, the
// iterated predictor can carry layer 0's contribution of measured samples from tick to tick
// and still produce bit for bit the plain rollout.
#include <array>
#include <cstdint>
#include <string>

#include "estimator/model_file.hpp"
#include "estimator/predictor.hpp"
#include "estimator/types.hpp"

namespace tandem::est {

// ~240 KB: place it in static storage (or allocate it once at start-up), never on the stack.
// Kernels use AVX2 (pmaddwd) when compiled for it and portable loops otherwise; both give the
// same bits.
class FixedMlp {
 public:
  // Layer-0 sums are padded to a multiple of 8 outputs so the SIMD kernel needs no tail;
  // callers' accumulators for accumulate_position() / finish() hold kAccLen int32.
  static constexpr int kAccLen = 104;
  static constexpr int kTanhStepBits = 7;  // table step 2^-7: interpolation error < 0.2 LSB
  static constexpr std::int32_t kTanhInMax = (8 << kTanhInFracBits) - 1;
  static constexpr int kTanhTableSize = (8 << kTanhStepBits) + 1;

  // Start-up: validates `m` exactly like the model loader, then derives integer weights,
  // biases and multipliers. Returns "" or "field '<name>': <what>"; on error the object is
  // left unusable (initialized() == false).
  std::string init(const ModelFile& m);
  bool initialized() const { return initialized_; }
  Activation activation() const { return activation_; }

  // SI sample -> int16 z-scores (saturating at +-kInputQMax; NaN becomes 0, i.e. the mean).
  void quantize_sample(const Sample& x, std::int16_t* q) const;
  Sample dequantize_sample(const std::int16_t* q) const;

  // acc[0..kAccLen) += (layer-0 block of window `position`) * q[0..kChannels); the padding
  // outputs stay 0.
  void accumulate_position(int position, const std::int16_t* q, std::int32_t* acc) const;
  // From layer 0's bias-free sum over all positions to the int16 output sample.
  void finish(const std::int32_t* acc, std::int16_t* out) const;
  // The same two without SIMD: what non-AVX2 targets run; tests check both agree bit for bit.
  void accumulate_position_portable(int position, const std::int16_t* q, std::int32_t* acc) const;
  void finish_portable(const std::int32_t* acc, std::int16_t* out) const;
  // Plain forward pass of a whole int16 window (kInputs, position-major).
  void forward(const std::int16_t* window, std::int16_t* out) const;

  // The activation table on its own (Q3.20 in, saturating at +-kTanhInMax; Q15 out).
  std::int16_t tanh_q15(std::int32_t q20) const;

 private:
  // Requantization of 8 rows, round(acc * multiplier / 2^shift), stored in the lane order of
  // the AVX2 code (even rows, odd rows). The product (|p| < 2^62) is offset by 2^62 so that a
  // logical shift (all AVX2 has for 64-bit lanes) gives the floor: ((p + 2^62 + 2^(s-1)) >> s)
  // - 2^(62-s). Padding rows have multiplier 0 and produce 0.
  struct Requant8 {
    std::array<std::int32_t, 8> multiplier{};  // in [2^30, 2^31)
    std::array<std::int64_t, 8> add{};         // [even rows | odd rows]: 2^62 + 2^(s-1)
    std::array<std::int64_t, 8> shift{};       // 1..62
    std::array<std::int64_t, 8> unbias{};      // 2^62 >> s
    void set(int row, double multiplier_real);
    std::int64_t apply(int row, std::int32_t acc) const;
  };
  enum class Act : std::uint8_t { relu, tanh, output };
  template <bool kSimd>
  void accumulate_impl(int position, const std::int16_t* q, std::int32_t* acc) const;
  template <bool kSimd>
  void finish_impl(const std::int32_t* acc, std::int16_t* out) const;
  template <bool kSimd>
  void activate8(Act act, const std::int32_t* sum, const Requant8& r, std::int16_t* out) const;

  bool initialized_ = false;
  Activation activation_ = Activation::relu;
  Scaler scaler_{};
  float input_scale_ = 1.0f;
  // Layer 0 is stored by window position, then channel pair, then output, then the pair
  // ([k][c/2][o][c%2]): one position is one contiguous block, and a pair of channels times a
  // broadcast pair of inputs is one multiply-add of int16 pairs into int32 (x86 pmaddwd).
  static constexpr int kPairs = kChannels / 2;
  std::array<std::int16_t, kWindow * kPairs * kAccLen * 2> w0_{};
  // Layers 1-3 in blocks of 8 outputs: [o/8][i/2][o%8][i%2], so 8 outputs times one
  // broadcast input pair is again one pmaddwd, with no horizontal sums.
  static constexpr int kBlockLen = (kHidden / 2) * 16;  // one block of 8 outputs
  std::array<std::array<std::int16_t, kAccLen / 8 * kBlockLen>, kHiddenLayers - 1> wh_{};
  std::array<std::int16_t, kBlockLen> w_out_{};  // 6 outputs padded to one block
  std::array<std::array<std::int32_t, kAccLen>, kHiddenLayers> b_hidden_{};
  std::array<std::int32_t, 8> b_out_{};
  std::array<std::array<Requant8, kAccLen / 8>, kHiddenLayers> rq_hidden_{};
  Requant8 rq_out_{};
  std::array<std::int16_t, kTanhTableSize> tanh_table_{};
};

// The paper's iterated rollout in integer arithmetic. `carry` (the default) keeps, for each of
// the last kWindow start times, the running layer-0 sum of the measured samples, so a tick
// costs one 150 x 600 update on push plus the predicted samples and layers 1-3 per step;
// `plain` recomputes 50 full forward passes and exists to prove the two are equal.
// ~68 KB of state: static storage or one start-up allocation. `net` must outlive it.
class FixedIteratedPredictor final : public Predictor {
 public:
  enum class Mode : std::uint8_t { carry, plain };
  explicit FixedIteratedPredictor(const FixedMlp& net, Mode mode = Mode::carry);

  const char* name() const override;
  void reset() override;
  void push(const Sample& x) override;
  bool ready() const override { return count_ == kWindow; }
  void predict(int horizon, Prediction& out) override;

  // The int16 rollout of the last predict() (step j at [j * kChannels]); for tests.
  const std::int16_t* rollout_q() const { return &roll_[kInputs]; }

 private:
  const FixedMlp& net_;
  Mode mode_;
  std::array<std::int16_t, 2 * kInputs> ring_{};  // every sample twice: contiguous window
  int head_ = 0;                                  // slot of the oldest sample
  int count_ = 0;
  // partial_[s] = sum over the measured samples since start time a (a mod kWindow == s) of
  // W_{t - a} x(t); slot `head_` holds the sum of the current full window.
  std::array<std::int32_t, kWindow * FixedMlp::kAccLen> partial_{};
  std::array<std::int16_t, kInputs + kMaxHorizon * kChannels> roll_{};
};

}  // namespace tandem::est
