#include "estimator/mlp_fixed.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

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
void block_matvec(const std::int16_t* w, const std::int32_t* bias, int blocks, int in,
                  const std::int16_t* x, std::int32_t* out) {
  const int pairs = in / 2;
  for (int b = 0; b < blocks; ++b) {
    const std::int16_t* wb = w + static_cast<std::ptrdiff_t>(b) * pairs * 16;
#if defined(__AVX2__)
    __m256i acc = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bias + 8 * b));
    for (int p = 0; p < pairs; ++p) {
      std::int32_t xp;
      std::memcpy(&xp, x + 2 * p, sizeof xp);
      const __m256i wv = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(wb + 16 * p));
      acc = _mm256_add_epi32(acc, _mm256_madd_epi16(wv, _mm256_set1_epi32(xp)));
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + 8 * b), acc);
#else
    for (int j = 0; j < 8; ++j) {
      std::int32_t s = bias[8 * b + j];
      for (int p = 0; p < pairs; ++p)
        s += wb[16 * p + 2 * j] * x[2 * p] + wb[16 * p + 2 * j + 1] * x[2 * p + 1];
      out[8 * b + j] = s;
    }
#endif
  }
}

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
      int e = 0;
      const double f = std::frexp(mult, &e);
      std::int64_t mq = std::llround(std::ldexp(f, 31));
      if (mq == (std::int64_t{1} << 31)) {
        mq >>= 1;
        ++e;
      }
      const Requant r{static_cast<std::int32_t>(mq), 31 - e};
      const auto b = static_cast<std::int32_t>(bias_q(w, q, l, o));
      if (l + 1 < kLayers) {
        rq_hidden_[l][o] = r;
        b_hidden_[l][o] = b;
      } else {
        rq_out_[o] = r;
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

void FixedMlp::accumulate_position(int position, const std::int16_t* q, std::int32_t* acc) const {
  const std::int16_t* wk = &w0_[static_cast<std::size_t>(position) * kPairs * kAccLen * 2];
#if defined(__AVX2__)
  __m256i x[kPairs];
  for (int p = 0; p < kPairs; ++p) {
    const auto lo = static_cast<std::uint16_t>(q[2 * p]), hi = static_cast<std::uint16_t>(q[2 * p + 1]);
    x[p] = _mm256_set1_epi32(static_cast<int>(static_cast<std::uint32_t>(lo) | (static_cast<std::uint32_t>(hi) << 16)));
  }
  for (int o = 0; o < kAccLen; o += 8) {
    auto* dst = reinterpret_cast<__m256i*>(acc + o);
    __m256i a = _mm256_loadu_si256(dst);
    for (int p = 0; p < kPairs; ++p)
      a = _mm256_add_epi32(a, _mm256_madd_epi16(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(
                                                    wk + (p * kAccLen + o) * 2)),
                                                x[p]));
    _mm256_storeu_si256(dst, a);
  }
#else
  for (int p = 0; p < kPairs; ++p) {
    const std::int32_t x0 = q[2 * p], x1 = q[2 * p + 1];
    const std::int16_t* wp = wk + p * kAccLen * 2;
    for (int o = 0; o < kAccLen; ++o) acc[o] += wp[2 * o] * x0 + wp[2 * o + 1] * x1;
  }
#endif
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

std::int16_t FixedMlp::activate(std::int32_t acc, Requant r) const {
  const std::int64_t v = apply(acc, r);
  if (activation_ == Activation::relu) return saturate16(v, 0, kQMax);
  return tanh_q15(static_cast<std::int32_t>(std::clamp<std::int64_t>(v, -kTanhInMax, kTanhInMax)));
}

void FixedMlp::finish(const std::int32_t* acc, std::int16_t* out) const {
  std::array<std::int16_t, kAccLen> h{};
  std::array<std::int32_t, kAccLen> sum{};
  for (int o = 0; o < kHidden; ++o) h[o] = activate(acc[o] + b_hidden_[0][o], rq_hidden_[0][o]);
  for (int l = 1; l < kHiddenLayers; ++l) {
    block_matvec(wh_[l - 1].data(), b_hidden_[l].data(), kAccLen / 8, kHidden, h.data(), sum.data());
    for (int o = 0; o < kHidden; ++o) h[o] = activate(sum[o], rq_hidden_[l][o]);
  }
  block_matvec(w_out_.data(), b_out_.data(), 1, kHidden, h.data(), sum.data());
  for (int o = 0; o < kChannels; ++o)
    out[o] = saturate16(apply(sum[o], rq_out_[o]), -kInputQMax, kInputQMax);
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
  horizon = std::clamp(horizon, 1, kMaxHorizon);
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
