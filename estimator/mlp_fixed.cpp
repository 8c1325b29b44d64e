#include "estimator/mlp_fixed.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "estimator/horizon.hpp"
#include "estimator/scaler.hpp"

#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace tandem::est {
namespace {

constexpr int kLayers = MlpWeights::kLayers;
constexpr auto kSizes = MlpWeights::kSizes;

std::int16_t saturate16(std::int64_t v, std::int64_t lo, std::int64_t hi) {
  return static_cast<std::int16_t>(std::clamp(v, lo, hi));
}

// out[o] = bias[o] + sum_i w[o][i] x[i] for `blocks` blocks of 8 outputs over `in` inputs
// (even), weights in the [o/8][i/2][o%8][i%2] layout. Partial sums cannot overflow in any
// order: check_quant() bounds sum |w| * max|x| + |b| for every row.
void matvec_portable(const std::int16_t* w, const std::int32_t* bias, int blocks, int in,
                     const std::int16_t* x, std::int32_t* out) {
  const int pairs = in / 2;
  for (int b = 0; b < blocks; ++b) {
    const std::int16_t* wb = w + static_cast<std::ptrdiff_t>(b) * pairs * 16;
    // The 8 outputs innermost: what the compiler turns into NEON / SSE multiply-adds.
    std::int32_t acc[8];
    std::memcpy(acc, bias + 8 * b, sizeof acc);
    for (int p = 0; p < pairs; ++p) {
      const std::int32_t x0 = x[2 * p], x1 = x[2 * p + 1];
      const std::int16_t* wp = wb + 16 * p;
      for (int j = 0; j < 8; ++j) acc[j] += wp[2 * j] * x0 + wp[2 * j + 1] * x1;
    }
    std::memcpy(out + 8 * b, acc, sizeof acc);
  }
}

#if defined(__AVX2__)
__m256i load256(const void* p) { return _mm256_loadu_si256(static_cast<const __m256i*>(p)); }

// Up to 4 blocks share each broadcast input pair, so the loop is one load + one pmaddwd + one
// add per 16 multiply-adds.
template <int G>
void matvec_group(const std::int16_t* w, const std::int32_t* bias, int b0, int pairs,
                  const std::int16_t* x, std::int32_t* out) {
  __m256i acc[G];
  for (int g = 0; g < G; ++g) acc[g] = load256(bias + 8 * (b0 + g));
  for (int p = 0; p < pairs; ++p) {
    std::int32_t xp;
    std::memcpy(&xp, x + 2 * p, sizeof xp);
    const __m256i xv = _mm256_set1_epi32(xp);
    for (int g = 0; g < G; ++g)
      acc[g] = _mm256_add_epi32(
          acc[g], _mm256_madd_epi16(load256(w + (static_cast<std::ptrdiff_t>(b0 + g) * pairs + p) * 16), xv));
  }
  for (int g = 0; g < G; ++g) _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + 8 * (b0 + g)), acc[g]);
}

void matvec_simd(const std::int16_t* w, const std::int32_t* bias, int blocks, int in,
                 const std::int16_t* x, std::int32_t* out) {
  int b = 0;
  for (; b + 4 <= blocks; b += 4) matvec_group<4>(w, bias, b, in / 2, x, out);
  for (; b < blocks; ++b) matvec_group<1>(w, bias, b, in / 2, x, out);
}

__m256i clamp64(__m256i v, __m256i lo, __m256i hi) {
  v = _mm256_blendv_epi8(v, lo, _mm256_cmpgt_epi64(lo, v));
  return _mm256_blendv_epi8(v, hi, _mm256_cmpgt_epi64(v, hi));
}
#endif

template <bool kSimd>
void matvec(const std::int16_t* w, const std::int32_t* bias, int blocks, int in,
            const std::int16_t* x, std::int32_t* out) {
#if defined(__AVX2__)
  if constexpr (kSimd) return matvec_simd(w, bias, blocks, in, x, out);
#endif
  matvec_portable(w, bias, blocks, in, x, out);
}

constexpr std::int64_t kOffset = std::int64_t{1} << 62;

std::size_t block_index(int o, int i, int in) {
  return ((static_cast<std::size_t>(o / 8) * (in / 2) + static_cast<std::size_t>(i / 2)) * 8 +
          static_cast<std::size_t>(o % 8)) * 2 + static_cast<std::size_t>(i % 2);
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

  for (int l = 0; l < kLayers; ++l) {
    const int in = kSizes[l], out = kSizes[l + 1];
    for (int o = 0; o < out; ++o) {
      // check_quant() guarantees the multiplier range and |bias| < 2^31.
      const double mult = layer_input_scale(q, l) * static_cast<double>(q.weight_scale[l][o]) /
                          layer_requant_scale(q, activation_, l);
      const auto b = static_cast<std::int32_t>(bias_q(w, q, l, o));
      if (l + 1 < kLayers) {
        rq_hidden_[l][o / 8].set(o % 8, mult);
        b_hidden_[l][o] = b;
      } else {
        rq_out_.set(o, mult);
        b_out_[o] = b;
      }
      for (int i = 0; i < in; ++i) {
        const std::int16_t v = weight_q(w, q, l, o * in + i);
        if (l == 0) {
          const int pos = i / kChannels, c = i % kChannels;
          w0_[((static_cast<std::size_t>(pos) * kPairs + c / 2) * kAccLen + o) * 2 + c % 2] = v;
        } else if (l + 1 < kLayers) {
          wh_[l - 1][block_index(o, i, in)] = v;
        } else {
          w_out_[block_index(o, i, in)] = v;
        }
      }
    }
  }
  for (int k = 0; k < kTanhTableSize; ++k) {
    const double x = std::ldexp(static_cast<double>(k), -kTanhStepBits);
    tanh_table_[k] = saturate16(std::llround(std::tanh(x) * 32768.0), 0, kQMax);
  }
  initialized_ = true;
  return {};
}

void FixedMlp::quantize_sample(const Sample& x, std::int16_t* q) const {
  const Sample z = normalize(scaler_, x);
  for (int c = 0; c < kChannels; ++c) {
    const float v = z[c] / input_scale_;
    q[c] = std::isnan(v) ? std::int16_t{0}
                         : static_cast<std::int16_t>(round_saturate(static_cast<double>(v), kInputQMax));
  }
}

Sample FixedMlp::dequantize_sample(const std::int16_t* q) const {
  Sample z;
  for (int c = 0; c < kChannels; ++c) z[c] = static_cast<float>(q[c]) * input_scale_;
  return denormalize(scaler_, z);
}

void FixedMlp::Requant8::set(int row, double multiplier_real) {
  int e = 0;
  const double f = std::frexp(multiplier_real, &e);
  std::int64_t m = std::llround(std::ldexp(f, 31));
  if (m == (std::int64_t{1} << 31)) {
    m >>= 1;
    ++e;
  }
  const int lane = (row % 2) * 4 + row / 2;
  multiplier[row] = static_cast<std::int32_t>(m);
  shift[lane] = 31 - e;
  add[lane] = kOffset + (std::int64_t{1} << (shift[lane] - 1));
  unbias[lane] = kOffset >> shift[lane];
}

std::int64_t FixedMlp::Requant8::apply(int row, std::int32_t acc) const {
  const int lane = (row % 2) * 4 + row / 2;
  if (shift[lane] == 0) return 0;  // padding row
  const std::int64_t p = static_cast<std::int64_t>(acc) * multiplier[row];
  // The true sum p + add lies in [0, 2^64): add as unsigned (wrapping) to get it exactly.
  const std::uint64_t u = static_cast<std::uint64_t>(p) + static_cast<std::uint64_t>(add[lane]);
  return static_cast<std::int64_t>(u >> shift[lane]) - unbias[lane];
}

template <bool kSimd>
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
    for (int o = 0; o < kAccLen; o += 8) {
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
    for (int o = 0; o < kAccLen; ++o) acc[o] += wp[2 * o] * x0 + wp[2 * o + 1] * x1;
  }
}

void FixedMlp::accumulate_position(int position, const std::int16_t* q, std::int32_t* acc) const {
  accumulate_impl<true>(position, q, acc);
}
void FixedMlp::accumulate_position_portable(int position, const std::int16_t* q,
                                            std::int32_t* acc) const {
  accumulate_impl<false>(position, q, acc);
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

template <bool kSimd>
void FixedMlp::activate8(Act act, const std::int32_t* sum, const Requant8& r, std::int16_t* out) const {
  const std::int64_t lo = act == Act::relu ? 0 : act == Act::tanh ? -kTanhInMax : -kInputQMax;
  const std::int64_t hi = act == Act::relu ? kQMax : act == Act::tanh ? kTanhInMax : kInputQMax;
#if defined(__AVX2__)
  if constexpr (kSimd) {
    const __m256i acc = load256(sum), m = load256(r.multiplier.data());
    const __m256i lov = _mm256_set1_epi64x(lo), hiv = _mm256_set1_epi64x(hi);
    const auto half = [&](__m256i p, int k) {  // k = 0: even rows, 4: odd rows
      const __m256i u = _mm256_add_epi64(p, load256(&r.add[k]));
      const __m256i v = _mm256_sub_epi64(_mm256_srlv_epi64(u, load256(&r.shift[k])), load256(&r.unbias[k]));
      return clamp64(v, lov, hiv);
    };
    const __m256i even = half(_mm256_mul_epi32(acc, m), 0);
    const __m256i odd = half(_mm256_mul_epi32(_mm256_srli_epi64(acc, 32), _mm256_srli_epi64(m, 32)), 4);
    __m256i v = _mm256_blend_epi32(even, _mm256_slli_epi64(odd, 32), 0xAA);
    if (act == Act::tanh) {
      constexpr int kFracBits = kTanhInFracBits - kTanhStepBits;
      const __m256i a = _mm256_abs_epi32(v);
      // One 32-bit gather at byte offset 2 * idx yields table[idx] (low) and table[idx + 1].
      const __m256i g = _mm256_i32gather_epi32(reinterpret_cast<const int*>(tanh_table_.data()),
                                               _mm256_srli_epi32(a, kFracBits), 2);
      const __m256i t0 = _mm256_srai_epi32(_mm256_slli_epi32(g, 16), 16);
      const __m256i t1 = _mm256_srai_epi32(g, 16);
      const __m256i frac = _mm256_and_si256(a, _mm256_set1_epi32((1 << kFracBits) - 1));
      const __m256i step = _mm256_mullo_epi32(_mm256_sub_epi32(t1, t0), frac);
      const __m256i y = _mm256_add_epi32(
          t0, _mm256_srai_epi32(_mm256_add_epi32(step, _mm256_set1_epi32(1 << (kFracBits - 1))), kFracBits));
      v = _mm256_sign_epi32(y, v);
    }
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out),
                     _mm_packs_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1)));
    return;
  }
#endif
  for (int j = 0; j < 8; ++j) {
    const std::int64_t v = std::clamp(r.apply(j, sum[j]), lo, hi);
    out[j] = act == Act::tanh ? tanh_q15(static_cast<std::int32_t>(v)) : static_cast<std::int16_t>(v);
  }
}

template <bool kSimd>
void FixedMlp::finish_impl(const std::int32_t* acc, std::int16_t* out) const {
  constexpr int kBlocks = kAccLen / 8;
  const Act act = activation_ == Activation::relu ? Act::relu : Act::tanh;
  std::array<std::int16_t, kAccLen> h;
  std::array<std::int32_t, kAccLen> sum;
  for (int o = 0; o < kAccLen; ++o) sum[o] = acc[o] + b_hidden_[0][o];
  for (int b = 0; b < kBlocks; ++b) activate8<kSimd>(act, &sum[8 * b], rq_hidden_[0][b], &h[8 * b]);
  for (int l = 1; l < kHiddenLayers; ++l) {
    matvec<kSimd>(wh_[l - 1].data(), b_hidden_[l].data(), kBlocks, kHidden, h.data(), sum.data());
    for (int b = 0; b < kBlocks; ++b) activate8<kSimd>(act, &sum[8 * b], rq_hidden_[l][b], &h[8 * b]);
  }
  matvec<kSimd>(w_out_.data(), b_out_.data(), 1, kHidden, h.data(), sum.data());
  std::int16_t y[8];
  activate8<kSimd>(Act::output, sum.data(), rq_out_, y);
  std::memcpy(out, y, sizeof(std::int16_t) * kChannels);
}

void FixedMlp::finish(const std::int32_t* acc, std::int16_t* out) const { finish_impl<true>(acc, out); }
void FixedMlp::finish_portable(const std::int32_t* acc, std::int16_t* out) const {
  finish_impl<false>(acc, out);
}

void FixedMlp::forward(const std::int16_t* window, std::int16_t* out) const {
  std::array<std::int32_t, kAccLen> acc{};
  for (int k = 0; k < kWindow; ++k) accumulate_position(k, window + k * kChannels, acc.data());
  finish(acc.data(), out);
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
}

void FixedIteratedPredictor::push(const Sample& x) {
  std::int16_t q[kChannels];
  net_.quantize_sample(x, q);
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
  std::int16_t* predicted = &roll_[kInputs];
  if (mode_ == Mode::plain) {
    std::memcpy(roll_.data(), &ring_[static_cast<std::size_t>(head_) * kChannels],
                sizeof(std::int16_t) * kInputs);
    for (int j = 0; j < horizon; ++j)
      net_.forward(&roll_[static_cast<std::size_t>(j) * kChannels], predicted + j * kChannels);
  } else {
    std::array<std::int32_t, FixedMlp::kAccLen> acc;
    for (int j = 0; j < horizon; ++j) {
      const int s = (head_ + j) % kWindow;
      std::memcpy(acc.data(), &partial_[static_cast<std::size_t>(s) * FixedMlp::kAccLen], sizeof acc);
      // Predicted sample k sits at window position kWindow - j + k during step j.
      for (int k = 0; k < j; ++k)
        net_.accumulate_position(kWindow - j + k, predicted + k * kChannels, acc.data());
      net_.finish(acc.data(), predicted + j * kChannels);
    }
  }
  for (int j = 0; j < horizon; ++j) out[j] = net_.dequantize_sample(predicted + j * kChannels);
}

}  // namespace tandem::est
