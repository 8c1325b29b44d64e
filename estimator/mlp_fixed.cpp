#include "estimator/mlp_fixed.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "estimator/horizon.hpp"
#include "estimator/prefetch.hpp"
#include "estimator/scaler.hpp"

#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace tandem::est {
namespace {

constexpr int kLayers = MlpWeights::kLayers;
constexpr auto kSizes = MlpWeights::kSizes;

#if defined(__AVX2__)
__m256i load256(const void* p) { return _mm256_loadu_si256(static_cast<const __m256i*>(p)); }
#endif

// out[o] = sum_i w[o][i] x[i] for `blocks` blocks of 8 outputs over kHidden int16 inputs,
// weights in the [o/8][i/2][o%8][i%2] layout. Partial sums cannot overflow in any order:
// check_quant() bounds sum |w| * 2^15 for every row.
void matvec_portable(const std::int16_t* w, int blocks, const std::int16_t* x, std::int32_t* out) {
  constexpr int kPairsIn = kHidden / 2;
  for (int b = 0; b < blocks; ++b) {
    const std::int16_t* wb = w + static_cast<std::ptrdiff_t>(b) * kPairsIn * 16;
    // The 8 outputs innermost: what the compiler turns into NEON / SSE multiply-adds.
    std::int32_t acc[8] = {};
    for (int p = 0; p < kPairsIn; ++p) {
      const std::int32_t x0 = x[2 * p], x1 = x[2 * p + 1];
      const std::int16_t* wp = wb + 16 * p;
      for (int j = 0; j < 8; ++j) acc[j] += wp[2 * j] * x0 + wp[2 * j + 1] * x1;
    }
    std::memcpy(out + 8 * b, acc, sizeof acc);
  }
}

#if defined(__AVX2__)
// Up to 4 blocks share each broadcast input pair: one load + one pmaddwd + one add per 16
// multiply-adds.
template <int G>
void matvec_group(const std::int16_t* w, int b0, const std::int16_t* x, std::int32_t* out) {
  constexpr int kPairsIn = kHidden / 2;
  __m256i acc[G];
  for (int g = 0; g < G; ++g) acc[g] = _mm256_setzero_si256();
  for (int p = 0; p < kPairsIn; ++p) {
    std::int32_t xp;
    std::memcpy(&xp, x + 2 * p, sizeof xp);
    const __m256i xv = _mm256_set1_epi32(xp);
    for (int g = 0; g < G; ++g)
      acc[g] = _mm256_add_epi32(
          acc[g], _mm256_madd_epi16(load256(w + (static_cast<std::ptrdiff_t>(b0 + g) * kPairsIn + p) * 16), xv));
  }
  for (int g = 0; g < G; ++g) _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + 8 * (b0 + g)), acc[g]);
}
#endif

void matvec(const std::int16_t* w, int blocks, const std::int16_t* x, std::int32_t* out, bool portable) {
#if defined(__AVX2__)
  if (portable) return matvec_portable(w, blocks, x, out);
  int b = 0;
  for (; b + 4 <= blocks; b += 4) matvec_group<4>(w, b, x, out);
  for (; b < blocks; ++b) matvec_group<1>(w, b, x, out);
#else
  (void)portable;
  matvec_portable(w, blocks, x, out);
#endif
}

// out[o] = bias[o] + sum_i w[o][i] h[i] exactly, for int32 h split as h = hi * 2^15 + lo
// (|hi| <= 2^15, 0 <= lo < 2^15): two int16 passes with int32 sums, joined in int64.
template <int kBlocks>
void matvec_wide(const std::int16_t* w, const std::int64_t* bias, const std::int32_t* h, std::int64_t* out,
                 bool portable) {
  std::array<std::int16_t, kHidden> hi, lo;
  for (int i = 0; i < kHidden; ++i) {
    hi[i] = static_cast<std::int16_t>(h[i] >> 15);
    lo[i] = static_cast<std::int16_t>(h[i] & 0x7fff);
  }
  std::array<std::int32_t, kBlocks * 8> s_hi, s_lo;
  matvec(w, kBlocks, hi.data(), s_hi.data(), portable);
  matvec(w, kBlocks, lo.data(), s_lo.data(), portable);
  for (int o = 0; o < kBlocks * 8; ++o)
    out[o] = static_cast<std::int64_t>(s_hi[o]) * 32768 + s_lo[o] + bias[o];
}

// Layer 0's residual weight (mlp_fixed.hpp): what the int16 weight `v` rounded away, in
// 2^-kResidualBits of its LSB.
std::int16_t residual_q(const MlpWeights& w, const QuantParams& q, int index, std::int16_t v) {
  const int row = index / kSizes[0];
  const double exact = static_cast<double>(w.w[0][static_cast<std::size_t>(index)]) /
                       static_cast<double>(q.weight_scale[0][static_cast<std::size_t>(row)]);
  return static_cast<std::int16_t>(
      round_saturate(std::ldexp(exact - v, FixedMlp::kResidualBits),
                     std::int64_t{1} << (FixedMlp::kResidualBits - 1)));
}

std::size_t block_index(int o, int i) {
  return ((static_cast<std::size_t>(o / 8) * (kHidden / 2) + static_cast<std::size_t>(i / 2)) * 8 +
          static_cast<std::size_t>(o % 8)) * 2 + static_cast<std::size_t>(i % 2);
}

// round(v / 2^s), half up; s = 0 leaves v.
std::int64_t shift_round(std::int64_t v, int s) {
  return s == 0 ? v : (v + (std::int64_t{1} << (s - 1))) >> s;
}

}  // namespace

std::string FixedMlp::init(const ModelFile& m) {
  initialized_ = false;
  if (std::string err = validate_model(m); !err.empty()) return err;
  const MlpWeights& w = m.weights;
  const QuantParams& q = m.quant;
  activation_ = w.activation;
  scaler_ = w.scaler;
  input_scale_ = q.input_scale;
  w0_.fill(0);
  b0_.fill(0);
  for (auto& wl : wh_) wl.fill(0);
  for (auto& bl : bh_) bl.fill(0);
  w_out_.fill(0);
  b_out_.fill(0);

  for (int l = 0; l < kLayers; ++l) {
    const int in = kSizes[l], out = kSizes[l + 1];
    for (int o = 0; o < out; ++o) {
      // check_quant() guarantees the multiplier range, the shifts and the bias bounds.
      if (l == 0) {
        rq0_[o].set(layer_input_scale(q, 0) * static_cast<double>(q.weight_scale[0][o]) /
                    layer_requant_scale(q, activation_, 0));
        b0_[o] = static_cast<std::int32_t>(bias_q(w, q, 0, o));
      } else if (l + 1 < kLayers) {
        bh_[l - 1][o] = bias_q(w, q, l, o);
        shift_h_[l - 1][o] = static_cast<std::uint8_t>(row_shift(w, q, l, o));
      } else {
        b_out_[o] = bias_q(w, q, l, o);
        shift_out_[o] = static_cast<std::uint8_t>(row_shift(w, q, l, o));
      }
      for (int i = 0; i < in; ++i) {
        const std::int16_t v = weight_q(w, q, l, o * in + i);
        if (l == 0) {
          const int pos = i / kChannels, c = i % kChannels;
          const std::size_t at =
              ((static_cast<std::size_t>(pos) * kPairs + c / 2) * kAccLen + o) * 2 + c % 2;
          w0_[at] = v;
          w0_[at + 2 * kRowLen] = residual_q(w, q, o * in + i, v);
        } else if (l + 1 < kLayers) {
          wh_[l - 1][block_index(o, i)] = v;
        } else {
          w_out_[block_index(o, i)] = v;
        }
      }
    }
  }
  for (int k = 0; k < kTanhTableSize; ++k) {
    const double x = std::ldexp(static_cast<double>(k), -kTanhStepBits);
    tanh_table_[k] = static_cast<std::int16_t>(std::clamp<long long>(std::llround(std::tanh(x) * 32768.0), 0, kQMax));
  }
  initialized_ = true;
  return {};
}

void FixedMlp::quantize_sample(const Sample& x, std::int16_t* q, SaturationCounts* sat) const {
  const Sample z = normalize(scaler_, x);
  for (int c = 0; c < kChannels; ++c) {
    const float v = z[c] / input_scale_;
    if (std::isnan(v)) {
      q[c] = 0;
      continue;
    }
    const std::int64_t r = round_saturate(static_cast<double>(v), kInputQMax);
    if (sat != nullptr && (r == kInputQMax || r == -kInputQMax) &&
        std::fabs(static_cast<double>(v)) > kInputQMax + 0.5)
      ++sat->input;
    q[c] = static_cast<std::int16_t>(r);
  }
}

Sample FixedMlp::dequantize_sample(const std::int16_t* q) const {
  Sample z;
  for (int c = 0; c < kChannels; ++c) z[c] = static_cast<float>(q[c]) * input_scale_;
  return denormalize(scaler_, z);
}

void FixedMlp::Requant::set(double multiplier_real) {
  int e = 0;
  // The sum arrives with kCarryFracBits (carried predictions) and kResidualBits (the residual
  // weights) more fractional bits.
  const double f = std::frexp(std::ldexp(multiplier_real, -kCarryFracBits - kResidualBits), &e);
  std::int64_t m = std::llround(std::ldexp(f, kMultiplierBits));
  if (m == (std::int64_t{1} << kMultiplierBits)) {
    m >>= 1;
    ++e;
  }
  multiplier = static_cast<std::int32_t>(m);
  shift = kMultiplierBits - e;
}

template <bool kSimd, int kRows>
void FixedMlp::accumulate_impl(int position, const std::int16_t* q, std::int32_t* acc) const {
  const std::int16_t* wk = &w0_[static_cast<std::size_t>(position) * kPairs * kAccLen * 2];
#if defined(__AVX2__)
  if constexpr (kSimd) {
    __m256i x[kPairs];
    for (int p = 0; p < kPairs; ++p) {
      std::int32_t xp;
      std::memcpy(&xp, q + 2 * p, sizeof xp);
      x[p] = _mm256_set1_epi32(xp);
    }
    for (int o = 0; o < kRows; o += 8) {
      __m256i a = load256(acc + o);
      for (int p = 0; p < kPairs; ++p)
        a = _mm256_add_epi32(a, _mm256_madd_epi16(load256(wk + (p * kAccLen + o) * 2), x[p]));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(acc + o), a);
    }
    return;
  }
#endif
  for (int p = 0; p < kPairs; ++p) {
    const std::int32_t x0 = q[2 * p], x1 = q[2 * p + 1];
    const std::int16_t* wp = wk + p * kAccLen * 2;
    for (int o = 0; o < kRows; ++o) acc[o] += wp[2 * o] * x0 + wp[2 * o + 1] * x1;
  }
}

void FixedMlp::accumulate_position(int position, const std::int16_t* q, std::int32_t* acc) const {
  accumulate_impl<true, kAccLen>(position, q, acc);
}
void FixedMlp::accumulate_position_portable(int position, const std::int16_t* q,
                                            std::int32_t* acc) const {
  accumulate_impl<false, kAccLen>(position, q, acc);
}

std::int16_t FixedMlp::tanh_q15(std::int32_t q20) const {
  constexpr int kFracBits = kTanhInFracBits - kTanhStepBits;
  const std::int32_t a = q20 < 0 ? (q20 < -kTanhInMax ? kTanhInMax : -q20) : std::min(q20, kTanhInMax);
  const std::int32_t idx = a >> kFracBits;
  const std::int32_t frac = a & ((1 << kFracBits) - 1);
  const std::int32_t lo = tanh_table_[idx], hi = tanh_table_[idx + 1];
  const std::int32_t v = lo + (((hi - lo) * frac + (1 << (kFracBits - 1))) >> kFracBits);
  return static_cast<std::int16_t>(q20 < 0 ? -v : v);
}

std::int32_t FixedMlp::activate(std::int64_t v, int layer, SaturationCounts* sat) const {
  if (activation_ == Activation::tanh) {
    const std::int64_t a = std::clamp<std::int64_t>(v, -kTanhInMax, kTanhInMax);
    return tanh_q15(static_cast<std::int32_t>(a));
  }
  if (v <= 0) return 0;
  if (v > kHiddenQMax) {
    if (sat != nullptr) ++sat->hidden[static_cast<std::size_t>(layer)];
    return static_cast<std::int32_t>(kHiddenQMax);
  }
  return static_cast<std::int32_t>(v);
}

void FixedMlp::accumulate_wide(int position, const std::int32_t* x, std::int32_t* acc,
                               std::int32_t* acc_lo) const {
  std::int16_t hi[kChannels], lo[kChannels];
  for (int c = 0; c < kChannels; ++c) {
    hi[c] = static_cast<std::int16_t>(x[c] >> kCarryFracBits);
    lo[c] = static_cast<std::int16_t>(x[c] & ((1 << kCarryFracBits) - 1));
  }
  // The fraction pass takes the int16 rows only: the residuals would refine by 2^-7 a term
  // that is already below one input LSB per sample (a quarter less work per predicted sample).
  // Carry and plain both do so, so they still agree bit for bit.
  if (portable_) {
    accumulate_impl<false, kAccLen>(position, hi, acc);
    accumulate_impl<false, kRowLen>(position, lo, acc_lo);
  } else {
    accumulate_impl<true, kAccLen>(position, hi, acc);
    accumulate_impl<true, kRowLen>(position, lo, acc_lo);
  }
}

void FixedMlp::finish(const std::int32_t* acc, const std::int32_t* acc_lo, std::int32_t* out,
                      SaturationCounts* sat) const {
  constexpr int kBlocks = kRowLen / 8;
  std::array<std::int32_t, kRowLen> h{};
  std::array<std::int64_t, kRowLen> sum;
  for (int o = 0; o < kHidden; ++o) {
    // |acc + bias| < 2^31 by check_quant()'s worst-case bound, the residual sums < 2^31 by
    // theirs; the fraction sums (acc_lo) < 2^25 (see quant.hpp). In all < 2^46 + 2^40.
    const std::int64_t whole =
        ((static_cast<std::int64_t>(acc[o]) + b0_[o]) << kResidualBits) + acc[o + kRowLen];
    const std::int64_t frac =
        (static_cast<std::int64_t>(acc_lo[o]) << kResidualBits) + acc_lo[o + kRowLen];
    h[o] = activate(rq0_[o].apply(whole * (std::int64_t{1} << kCarryFracBits) + frac), 0, sat);
  }
  for (int l = 1; l < kHiddenLayers; ++l) {
    matvec_wide<kBlocks>(wh_[l - 1].data(), bh_[l - 1].data(), h.data(), sum.data(), portable_);
    for (int o = 0; o < kHidden; ++o) h[o] = activate(shift_round(sum[o], shift_h_[l - 1][o]), l, sat);
  }
  matvec_wide<1>(w_out_.data(), b_out_.data(), h.data(), sum.data(), portable_);
  constexpr std::int64_t kOutMax = std::int64_t{kInputQMax} << kCarryFracBits;
  for (int c = 0; c < kChannels; ++c) {
    const std::int64_t v = shift_round(sum[c], shift_out_[c] - kCarryFracBits);
    if (sat != nullptr && (v > kOutMax || v < -kOutMax)) ++sat->output;
    out[c] = static_cast<std::int32_t>(std::clamp(v, -kOutMax, kOutMax));
  }
}

void FixedMlp::forward(const std::int32_t* window, std::int32_t* out, SaturationCounts* sat) const {
  std::array<std::int32_t, kAccLen> acc{}, acc_lo{};
  for (int k = 0; k < kWindow; ++k) accumulate_wide(k, window + k * kChannels, acc.data(), acc_lo.data());
  finish(acc.data(), acc_lo.data(), out, sat);
}

Sample FixedMlp::dequantize_wide(const std::int32_t* q) const {
  Sample z;
  const float lsb = std::ldexp(input_scale_, -kCarryFracBits);
  for (int c = 0; c < kChannels; ++c) z[c] = static_cast<float>(q[c]) * lsb;
  return denormalize(scaler_, z);
}

FixedIteratedPredictor::FixedIteratedPredictor(const FixedMlp& net, Mode mode)
    : net_(net), mode_(mode) {}

const char* FixedIteratedPredictor::name() const {
  return mode_ == Mode::carry ? "mlp-fixed" : "mlp-fixed-plain";
}

void FixedIteratedPredictor::reset() {
  head_ = 0;
  count_ = 0;
  ring_.fill(0);
  partial_.fill(0);
  sat_ = SaturationCounts{};
}

void FixedIteratedPredictor::push(const Sample& x) {
  std::int16_t q[kChannels];
  net_.quantize_sample(x, q, &sat_);
  const int slot = head_;  // slot of this sample == slot of the sum that starts with it
  std::memcpy(&ring_[static_cast<std::size_t>(slot) * kChannels], q, sizeof q);
  std::memcpy(&ring_[static_cast<std::size_t>(slot + kWindow) * kChannels], q, sizeof q);
  head_ = slot + 1 == kWindow ? 0 : slot + 1;
  if (count_ < kWindow) ++count_;
  if (mode_ != Mode::carry) return;

  // R_j(t+1) = R_{j+1}(t) + W_{149-j} x(t+1): every open sum gains this sample at the window
  // position it will occupy in that sum; the sum of the window that just fell out restarts.
  constexpr int kLen = FixedMlp::kAccLen;
  std::fill_n(&partial_[static_cast<std::size_t>(slot) * kLen], kLen, 0);
  for (int s = 0; s < kWindow; ++s) {
    const int position = slot >= s ? slot - s : slot - s + kWindow;
    net_.accumulate_position(position, q, &partial_[static_cast<std::size_t>(s) * kLen]);
  }
}

void FixedIteratedPredictor::predict(int horizon, Prediction& out) {
  horizon = clamp_horizon(horizon);
  std::int32_t* predicted = &roll_[kInputs];
  if (mode_ == Mode::plain) {
    const std::int16_t* window = &ring_[static_cast<std::size_t>(head_) * kChannels];
    for (int i = 0; i < kInputs; ++i) roll_[i] = std::int32_t{window[i]} * (1 << kCarryFracBits);
    for (int j = 0; j < horizon; ++j)
      net_.forward(&roll_[static_cast<std::size_t>(j) * kChannels], predicted + j * kChannels, &sat_);
  } else {
    std::array<std::int32_t, FixedMlp::kAccLen> acc, acc_lo;
    for (int j = 0; j < horizon; ++j) {
      const int s = (head_ + j) % kWindow;
      std::memcpy(acc.data(), &partial_[static_cast<std::size_t>(s) * FixedMlp::kAccLen], sizeof acc);
      acc_lo.fill(0);
      // Predicted sample k sits at window position kWindow - j + k during step j.
      for (int k = 0; k < j; ++k)
        net_.accumulate_wide(kWindow - j + k, predicted + k * kChannels, acc.data(), acc_lo.data());
      net_.finish(acc.data(), acc_lo.data(), predicted + j * kChannels, &sat_);
    }
  }
  for (int j = 0; j < horizon; ++j) out[j] = net_.dequantize_wide(predicted + j * kChannels);
}

// The network's arrays are the object itself (no indirection), the predictor's state likewise.
void FixedMlp::prefetch() const {
  touch_lines(this, sizeof(*this));
}

void FixedIteratedPredictor::prefetch() const {
  net_.prefetch();
  touch_lines(ring_.data(), sizeof(ring_));
  touch_lines(partial_.data(), sizeof(partial_));
  touch_lines(roll_.data(), sizeof(roll_));
}

}  // namespace tandem::est
