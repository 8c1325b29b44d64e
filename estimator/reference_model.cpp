#include "estimator/reference_model.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "estimator/scaler.hpp"

namespace tandem::est {
namespace {

constexpr int kLayers = MlpWeights::kLayers;
constexpr auto kSizes = MlpWeights::kSizes;
constexpr double kPi = 3.14159265358979323846;
constexpr int kCarryUnits = 2 * kChannels;  // persistence: relu(+z_c), relu(-z_c) per channel
constexpr double kTanhCarryGain = 0.25;     // tanh persistence stays in the near-linear range
constexpr double kPersistence = 0.99;
constexpr double kCorrectionRms = 0.02;

// std::mt19937_64 is specified bit for bit; std:: distributions are not, hence these two.
class Draw {
 public:
  explicit Draw(std::uint64_t seed) : gen_(seed) {}
  double uniform() { return static_cast<double>(gen_() >> 11) * 0x1.0p-53; }
  double normal() {
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * uniform());
  }

 private:
  std::mt19937_64 gen_;
};

double activate(Activation a, double v) { return a == Activation::relu ? std::max(v, 0.0) : std::tanh(v); }

}  // namespace

Scaler reference_scaler(std::uint64_t seed) {
  Draw d(seed ^ 0x5ca1e5ULL);
  constexpr Sample kMean = {0.05f, -0.02f, 0.0f, 0.0f, 0.0f, 0.0f};
  constexpr Sample kStd = {0.25f, 0.2f, 0.05f, 0.6f, 0.5f, 0.15f};
  Scaler s;
  for (int c = 0; c < kChannels; ++c) {
    s.mean[c] = kMean[c] + static_cast<float>(0.01 * d.normal());
    s.std[c] = kStd[c] * static_cast<float>(1.0 + 0.1 * (d.uniform() - 0.5));
  }
  return s;
}

MlpWeights make_reference_weights(const ReferenceOptions& opt) {
  Draw d(opt.seed);
  MlpWeights w;
  w.activation = opt.activation;
  w.scaler = reference_scaler(opt.seed);
  const bool relu = opt.activation == Activation::relu;
  for (int l = 0; l < kLayers; ++l) {
    const int in = kSizes[l], out = kSizes[l + 1];
    const double sd = std::sqrt((relu ? 2.0 : 1.0) / in);
    w.w[l].resize(static_cast<std::size_t>(in) * out);
    w.b[l].resize(static_cast<std::size_t>(out));
    for (auto& v : w.w[l]) v = static_cast<float>(sd * d.normal());
    for (auto& v : w.b[l]) v = static_cast<float>(0.01 * d.normal());
  }
  if (!opt.persistence) return w;

  // The last layer becomes "previous sample + small correction"; the carry units of every
  // hidden layer pass the newest sample along and read nothing else.
  const auto row = [&](int l, int o) { return &w.w[l][static_cast<std::size_t>(o) * kSizes[l]]; };
  const double g = relu ? 1.0 : kTanhCarryGain;
  for (int l = 0; l < kHiddenLayers; ++l)
    for (int u = 0; u < kCarryUnits; ++u) {
      float* r = row(l, u);
      std::fill_n(r, kSizes[l], 0.0f);
      w.b[l][u] = 0.0f;
      if (!relu && u >= kChannels) continue;  // tanh is odd: one unit per channel suffices
      const int c = u % kChannels;
      const double sign = u < kChannels ? 1.0 : -1.0;
      if (l == 0) {
        r[(kWindow - 1) * kChannels + c] = static_cast<float>(sign * g);
      } else {
        r[u] = 1.0f;
      }
    }
  // The correction's rms over the random units, with rms(h) ~ 1 for He / Xavier layers.
  const double corr_sd = kCorrectionRms / std::sqrt(static_cast<double>(kHidden - kCarryUnits));
  for (int c = 0; c < kChannels; ++c) {
    float* r = row(kLayers - 1, c);
    for (int i = 0; i < kHidden; ++i) r[i] = static_cast<float>(corr_sd * d.normal());
    for (int u = 0; u < kCarryUnits; ++u) r[u] = 0.0f;
    if (relu) {
      r[c] = static_cast<float>(kPersistence);
      r[kChannels + c] = static_cast<float>(-kPersistence);
    } else {
      // Only the first kChannels carry units are used by tanh; the others stay silent.
      r[c] = static_cast<float>(kPersistence / g);
    }
    w.b[kLayers - 1][c] = 0.0f;
  }
  return w;
}

ModelFile make_reference_model(const ReferenceOptions& opt) {
  ModelFile m;
  m.weights = make_reference_weights(opt);
  const std::vector<float> cal = reference_windows(opt.seed + 1, 32, m.weights.scaler);
  m.quant = quantize(m.weights, cal);
  return m;
}

std::string write_reference_model(const std::string& path, const ReferenceOptions& opt) {
  return save_model(path, make_reference_model(opt));
}

std::vector<float> reference_windows(std::uint64_t seed, int count, const Scaler& s, int length) {
  Draw d(seed);
  length = std::max(length, 0);
  const std::size_t run = static_cast<std::size_t>(length) * kChannels;
  std::vector<float> out(static_cast<std::size_t>(std::max(count, 0)) * run);
  constexpr int kAxes = 3, kTones = 3;
  for (int n = 0; n < count; ++n) {
    for (int axis = 0; axis < kAxes; ++axis) {
      double amp[kTones], omega[kTones], phase[kTones];
      for (int k = 0; k < kTones; ++k) {
        amp[k] = std::sqrt(2.0 / kTones) * (0.5 + d.uniform());
        omega[k] = 2.0 * kPi * (0.2 + 1.3 * d.uniform());
        phase[k] = 2.0 * kPi * d.uniform();
      }
      const double sd_v = static_cast<double>(s.std[axis]);
      for (int p = 0; p < length; ++p) {
        const double t = p * kSamplePeriodS;
        double v = 0.0, a = 0.0;
        for (int k = 0; k < kTones; ++k) {
          v += amp[k] * std::sin(omega[k] * t + phase[k]);
          a += amp[k] * omega[k] * std::cos(omega[k] * t + phase[k]);
        }
        float* row = &out[static_cast<std::size_t>(n) * run + static_cast<std::size_t>(p) * kChannels];
        row[axis] = static_cast<float>(static_cast<double>(s.mean[axis]) + sd_v * (v + 0.01 * d.normal()));
        row[kAxes + axis] = static_cast<float>(sd_v * a + 0.02 * static_cast<double>(s.std[kAxes + axis]) * d.normal());
      }
    }
  }
  return out;
}

void forward_reference(const MlpWeights& w, const double* z_in, double* z_out, LayerPeaks* peaks) {
  std::array<double, kInputs> a{}, b{};
  std::copy_n(z_in, kInputs, a.begin());
  for (int l = 0; l < kLayers; ++l) {
    const int in = kSizes[l], out = kSizes[l + 1];
    double peak = 0.0;
    for (int o = 0; o < out; ++o) {
      double acc = static_cast<double>(w.b[l][o]);
      const float* r = &w.w[l][static_cast<std::size_t>(o) * in];
      for (int i = 0; i < in; ++i) acc += static_cast<double>(r[i]) * a[i];
      b[o] = l + 1 < kLayers ? activate(w.activation, acc) : acc;
      peak = std::max(peak, std::fabs(b[o]));
    }
    if (peaks) (*peaks)[l] = std::max((*peaks)[l], peak);
    std::copy_n(b.begin(), out, a.begin());
  }
  std::copy_n(a.begin(), kChannels, z_out);
}

void rollout_reference(const MlpWeights& w, const double* z_window, int horizon, double* z_out,
                       LayerPeaks* peaks) {
  std::vector<double> win(z_window, z_window + kInputs);
  win.resize(static_cast<std::size_t>(kInputs) + static_cast<std::size_t>(horizon) * kChannels);
  for (int j = 0; j < horizon; ++j) {
    double* next = &win[static_cast<std::size_t>(kWindow + j) * kChannels];
    forward_reference(w, &win[static_cast<std::size_t>(j) * kChannels], next, peaks);
    std::copy_n(next, kChannels, z_out + static_cast<std::size_t>(j) * kChannels);
  }
}

}  // namespace tandem::est
