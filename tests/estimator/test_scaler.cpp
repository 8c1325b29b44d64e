#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "estimator/scaler.hpp"

namespace tandem::est {
namespace {

Scaler example() {
  Scaler s;
  s.mean = {0.05f, -0.02f, 0.0f, 0.1f, -0.3f, 9.81f};
  s.std = {0.25f, 0.2f, 0.05f, 0.6f, 0.5f, 0.15f};
  return s;
}

TEST(Scaler, MeanMapsToZeroAndOneStdToOne) {
  const Scaler s = example();
  Sample plus;
  for (int c = 0; c < kChannels; ++c) plus[c] = s.mean[c] + s.std[c];
  const Sample z0 = normalize(s, s.mean);
  const Sample z1 = normalize(s, plus);
  for (int c = 0; c < kChannels; ++c) {
    EXPECT_EQ(z0[c], 0.0f) << c;
    EXPECT_NEAR(z1[c], 1.0f, 1e-5f) << c;
  }
}

TEST(Scaler, DenormalizeInvertsNormalize) {
  const Scaler s = example();
  std::mt19937_64 gen(7);
  for (int n = 0; n < 10000; ++n) {
    Sample x;
    for (int c = 0; c < kChannels; ++c)
      x[c] = s.mean[c] + s.std[c] * (static_cast<float>(gen() >> 40) * 0x1.0p-24f * 20.0f - 10.0f);
    const Sample back = denormalize(s, normalize(s, x));
    for (int c = 0; c < kChannels; ++c) {
      // Two roundings of a value of size |x| + |mean|, each within half an ulp.
      const float tol = 4.0f * std::numeric_limits<float>::epsilon() *
                        (std::fabs(x[c]) + std::fabs(s.mean[c]) + s.std[c]);
      ASSERT_NEAR(back[c], x[c], tol) << "sample " << n << " channel " << c;
    }
  }
}

TEST(Scaler, RowsMatchPerSampleFunctions) {
  const Scaler s = example();
  constexpr int kRows = 150;
  using Rows = std::array<float, kRows * kChannels>;
  Rows rows{};
  for (int i = 0; i < kRows * kChannels; ++i) rows[i] = 0.01f * static_cast<float>(i % 97) - 0.4f;
  // z * std + mean may or may not be fused into one FMA depending on how the compiler
  // vectorised each loop: allow that one extra rounding (normalize divides, so it is exact).
  const auto check = [&](const Rows& in, const Rows& out, Sample (*one)(const Scaler&, const Sample&),
                         float ulps) {
    for (int r = 0; r < kRows; ++r) {
      Sample x;
      for (int c = 0; c < kChannels; ++c) x[c] = in[r * kChannels + c];
      const Sample y = one(s, x);
      for (int c = 0; c < kChannels; ++c)
        ASSERT_NEAR(out[r * kChannels + c], y[c],
                    ulps * std::numeric_limits<float>::epsilon() *
                        (std::fabs(y[c]) + std::fabs(s.mean[c]) + s.std[c]))
            << r << "," << c;
    }
  };
  Rows z = rows;
  normalize_rows(s, z.data(), kRows);
  check(rows, z, normalize, 0.0f);
  Rows back = z;
  denormalize_rows(s, back.data(), kRows);
  check(z, back, denormalize, 2.0f);
}

TEST(Scaler, FirstInvalidChannelFindsBadValues) {
  EXPECT_EQ(first_invalid_channel(example()), -1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  struct Case {
    int channel;
    bool mean;
    float value;
  };
  for (const Case k : {Case{2, true, nan}, Case{0, true, inf}, Case{4, false, 0.0f},
                       Case{5, false, -1.0f}, Case{1, false, nan}, Case{3, false, inf}}) {
    Scaler s = example();
    (k.mean ? s.mean : s.std)[k.channel] = k.value;
    EXPECT_EQ(first_invalid_channel(s), k.channel) << k.value;
  }
}

}  // namespace
}  // namespace tandem::est
