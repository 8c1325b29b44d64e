#include "estimator/mlp_float.hpp"

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "estimator/prefetch.hpp"

namespace tandem::est {
namespace {

constexpr int kPad = MlpFloat::kRowsPad;
constexpr int kOut = MlpFloat::kOutPad;

// Eight floats: one AVX register on the host; GCC lowers it to two NEON registers on aarch64
// and to SSE pairs without AVX, so the same code serves every build. Without AVX GCC warns that
// passing such a vector by value has a different ABI; these helpers have internal linkage and
// are inlined, so no call crosses that ABI.
#pragma GCC diagnostic ignored "-Wpsabi"
using V8 = float __attribute__((vector_size(32)));
constexpr int kLanes = 8;

inline V8 load8(const float* p) {
  V8 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store8(float* p, V8 v) { std::memcpy(p, &v, sizeof v); }
// Not `V8{} + s`: 0 + s is not an identity for s = -0, so GCC keeps the add.
inline V8 splat8(float s) { return V8{s, s, s, s, s, s, s, s}; }

// acc[0..Rows) += W x for a column-major Rows x cols slab W. The accumulator column lives in
// registers for the whole slab, so each weight is loaded once and never a partial sum. Every
// acc element sees its columns in order, one fused multiply-add each: the sum over a run of
// columns is the same whether it is done in one call or split over consecutive calls, which
// is what makes the reuse rollout equal to the plain one.
template <int Rows>
inline void gemv_acc(const float* __restrict w, const float* __restrict x, int cols,
                     float* __restrict acc) {
  static_assert(Rows % kLanes == 0);
  constexpr int kV = Rows / kLanes;
  // Fully unrolled loads and stores let GCC keep a[] in registers instead of on the stack.
  V8 a[kV];
#pragma GCC unroll 16
  for (int v = 0; v < kV; ++v) a[v] = load8(acc + kLanes * v);
  int i = 0;
  for (; i + 2 <= cols; i += 2) {
    const V8 x0 = splat8(x[i]);
    const V8 x1 = splat8(x[i + 1]);
    const float* col = w + static_cast<std::ptrdiff_t>(i) * Rows;
#pragma GCC unroll 16
    for (int v = 0; v < kV; ++v) {
      a[v] += load8(col + kLanes * v) * x0;
      a[v] += load8(col + Rows + kLanes * v) * x1;
    }
  }
  for (; i < cols; ++i) {
    const V8 xi = splat8(x[i]);
    const float* col = w + static_cast<std::ptrdiff_t>(i) * Rows;
#pragma GCC unroll 16
    for (int v = 0; v < kV; ++v) a[v] += load8(col + kLanes * v) * xi;
  }
#pragma GCC unroll 16
  for (int v = 0; v < kV; ++v) store8(acc + kLanes * v, a[v]);
}

// The 6-output layer has a single register of accumulators; four interleaved partial sums
// keep the multiply-adds from waiting on each other.
inline void gemv_out(const float* __restrict w, const float* __restrict x, int cols,
                     float* __restrict acc) {
  V8 a[4] = {};
  int i = 0;
  for (; i + 4 <= cols; i += 4)
    for (int u = 0; u < 4; ++u)
      a[u] += load8(w + static_cast<std::ptrdiff_t>(i + u) * kOut) * splat8(x[i + u]);
  for (; i < cols; ++i) a[0] += load8(w + static_cast<std::ptrdiff_t>(i) * kOut) * splat8(x[i]);
  store8(acc, load8(acc) + ((a[0] + a[1]) + (a[2] + a[3])));
}

void activate(Activation act, float* h) {
  Eigen::Map<Eigen::Array<float, kPad, 1>> v(h);
  if (act == Activation::tanh) {
    v = v.tanh();  // Eigen's vectorised rational approximation; libm's tanhf is ~10x slower
  } else {
    v = v.max(0.0f);
  }
}

// Messages are built with a stream: GCC 12 at -O3 raises a false -Wrestrict on chains of
// std::string operator+.
[[noreturn]] void fail(const std::ostringstream& msg) { throw std::invalid_argument(msg.str()); }

void check_vector(const std::vector<float>& v, std::size_t expected, const char* field, int l,
                  const char* shape) {
  if (v.size() != expected) {
    std::ostringstream m;
    m << "MlpWeights." << field << "[" << l << "]: expected " << expected << " floats (" << shape
      << "), got " << v.size();
    fail(m);
  }
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) {
      std::ostringstream m;
      m << "MlpWeights." << field << "[" << l << "][" << i << "]: expected a finite value, got "
        << v[i];
      fail(m);
    }
}

void check_layer(const MlpWeights& w, int l) {
  const auto li = static_cast<std::size_t>(l);
  const auto in = static_cast<std::size_t>(MlpWeights::kSizes[li]);
  const auto out = static_cast<std::size_t>(MlpWeights::kSizes[li + 1]);
  std::ostringstream shape;
  shape << out << " x " << in;
  check_vector(w.w[li], out * in, "w", l, shape.str().c_str());
  check_vector(w.b[li], out, "b", l, "bias");
}

// Row-major out x in (MlpWeights) into column-major with `pad` rows.
void transpose_in(const std::vector<float>& src, int out, int in, int pad, float* dst) {
  for (int o = 0; o < out; ++o)
    for (int i = 0; i < in; ++i)
      dst[static_cast<std::ptrdiff_t>(i) * pad + o] =
          src[static_cast<std::size_t>(o) * static_cast<std::size_t>(in) + static_cast<std::size_t>(i)];
}

}  // namespace

struct MlpFloat::Params {
  alignas(64) std::array<float, static_cast<std::size_t>(kInputs) * kPad> w1;
  alignas(64) std::array<float, kPad> b1;
  alignas(64) std::array<float, static_cast<std::size_t>(kHidden) * kPad> w2;
  alignas(64) std::array<float, kPad> b2;
  alignas(64) std::array<float, static_cast<std::size_t>(kHidden) * kPad> w3;
  alignas(64) std::array<float, kPad> b3;
  alignas(64) std::array<float, static_cast<std::size_t>(kHidden) * kOut> w4;
  alignas(64) std::array<float, kOut> b4;
};

void MlpFloat::prefetch() const {
  touch_lines(p_.get(), sizeof(Params));
}

MlpFloat::MlpFloat(const MlpWeights& w) : p_(new Params{}), activation_(w.activation) {
  if (w.activation != Activation::relu && w.activation != Activation::tanh) {
    std::ostringstream m;
    m << "MlpWeights.activation: expected relu (0) or tanh (1), got "
      << static_cast<int>(w.activation);
    fail(m);
  }
  for (int l = 0; l < MlpWeights::kLayers; ++l) check_layer(w, l);
  transpose_in(w.w[0], kHidden, kInputs, kPad, p_->w1.data());
  transpose_in(w.w[1], kHidden, kHidden, kPad, p_->w2.data());
  transpose_in(w.w[2], kHidden, kHidden, kPad, p_->w3.data());
  transpose_in(w.w[3], kChannels, kHidden, kOut, p_->w4.data());
  std::memcpy(p_->b1.data(), w.b[0].data(), sizeof(float) * kHidden);
  std::memcpy(p_->b2.data(), w.b[1].data(), sizeof(float) * kHidden);
  std::memcpy(p_->b3.data(), w.b[2].data(), sizeof(float) * kHidden);
  std::memcpy(p_->b4.data(), w.b[3].data(), sizeof(float) * kChannels);
}

MlpFloat::~MlpFloat() = default;

void MlpFloat::layer1_accumulate(int first_position, int count, const float* x,
                                 float* acc) const {
  const float* w = p_->w1.data() + static_cast<std::ptrdiff_t>(first_position) * kChannels * kPad;
  gemv_acc<kPad>(w, x, count * kChannels, acc);
}

void MlpFloat::head(const float* pre1, float* out) const {
  alignas(32) std::array<float, kPad> h1;
  alignas(32) std::array<float, kPad> h2;
  alignas(32) std::array<float, kPad> h3;
  for (int o = 0; o < kPad; ++o) h1[static_cast<std::size_t>(o)] = pre1[o] + p_->b1[static_cast<std::size_t>(o)];
  activate(activation_, h1.data());
  h2 = p_->b2;
  gemv_acc<kPad>(p_->w2.data(), h1.data(), kHidden, h2.data());
  activate(activation_, h2.data());
  h3 = p_->b3;
  gemv_acc<kPad>(p_->w3.data(), h2.data(), kHidden, h3.data());
  activate(activation_, h3.data());
  alignas(32) std::array<float, kOut> y = p_->b4;
  gemv_out(p_->w4.data(), h3.data(), kHidden, y.data());
  std::memcpy(out, y.data(), sizeof(float) * kChannels);
}

void MlpFloat::forward(const float* in, float* out) const {
  alignas(32) std::array<float, kPad> pre1{};
  layer1_accumulate(0, kWindow, in, pre1.data());
  head(pre1.data(), out);
}

}  // namespace tandem::est
