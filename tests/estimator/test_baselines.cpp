#include "estimator/baselines.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cfloat>
#include <cmath>
#include <memory>

#include "hal/sim/rng.hpp"

namespace tandem::est {
namespace {

using Coeffs = std::array<double, Poly8Predictor::kDegree + 2>;

// A polynomial in seconds relative to the newest sample, so values stay O(1) over the window
// and the horizon.
double poly(const Coeffs& c, int degree, double t) {
  double v = 0.0;
  for (int n = degree; n >= 0; --n) v = v * t + c[static_cast<std::size_t>(n)];
  return v;
}
double time_of(int position) { return (position - (kWindow - 1)) * kSamplePeriodS; }

// Random coefficients whose terms are each about `size` over the window's 0.75 s span.
Coeffs random_coeffs(sim::Rng& rng, double size) {
  Coeffs c{};
  const double span = kWindow * kSamplePeriodS;
  for (std::size_t n = 0; n < c.size(); ++n) c[n] = rng.uniform(-size, size) / std::pow(span, static_cast<double>(n));
  return c;
}

// In double the fit-and-extrapolate map reproduces any degree-8 polynomial to near machine
// precision relative to its amplification: this checks the map itself, without float inputs.
TEST(Poly8, MapReproducesDegree8PolynomialsInDouble) {
  const auto p = std::make_unique<Poly8Predictor>();
  sim::Rng rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const Coeffs c = random_coeffs(rng, 1.0);
    for (int h = 0; h < kMaxHorizon; ++h) {
      double pred = 0.0, scale = 0.0;
      for (int k = 0; k < kWindow; ++k) {
        const double y = poly(c, 8, time_of(k));
        pred += p->weight(h, k) * y;
        scale += std::abs(p->weight(h, k) * y);
      }
      const double truth = poly(c, 8, time_of(kWindow + h));
      ASSERT_NEAR(pred, truth, 1e-12 * scale + 1e-12) << "trial " << trial << " h " << h;
    }
  }
}

TEST(Poly8, AmplificationGrowsWithHorizonAndStaysBounded) {
  const auto p = std::make_unique<Poly8Predictor>();
  EXPECT_GT(p->amplification(0), 1.0);
  for (int h = 1; h < kMaxHorizon; ++h) EXPECT_GT(p->amplification(h), p->amplification(h - 1));
  // A well-conditioned construction gives a finite, moderate number (~1e5 at h = 100); the
  // normal equations on raw powers would produce garbage several orders larger or NaN.
  EXPECT_LT(p->amplification(kMaxHorizon - 1), 1e7);
  std::printf("  poly8 amplification: h=1 %.3g, h=50 %.3g, h=100 %.3g\n", p->amplification(0),
              p->amplification(kHorizon - 1), p->amplification(kMaxHorizon - 1));
}

// End to end through the float window, per channel with different polynomials. The bound is
// the float rounding of the inputs (half an ulp each) times the map's amplification.
TEST(Poly8, PredictorReproducesDegree8PolynomialPerChannel) {
  auto p = std::make_unique<Poly8Predictor>();
  sim::Rng rng(7);
  std::array<Coeffs, kChannels> c;
  for (auto& ci : c) ci = random_coeffs(rng, 0.5);
  // Push extra samples first so the window has wrapped; shift time so the last push is t = 0.
  const int extra = 37;
  for (int i = 0; i < kWindow + extra; ++i) {
    Sample s;
    for (std::size_t ch = 0; ch < s.size(); ++ch)
      s[ch] = static_cast<float>(poly(c[ch], 8, time_of(i - extra)));
    p->push(s);
  }
  ASSERT_TRUE(p->ready());
  auto out = std::make_unique<Prediction>();
  p->predict(kMaxHorizon, *out);
  for (int h = 0; h < kMaxHorizon; ++h)
    for (std::size_t ch = 0; ch < static_cast<std::size_t>(kChannels); ++ch) {
      const double truth = poly(c[ch], 8, time_of(kWindow + h));
      double max_in = 0.0;
      for (int k = 0; k < kWindow; ++k) max_in = std::max(max_in, std::abs(poly(c[ch], 8, time_of(k))));
      constexpr double kEps = static_cast<double>(FLT_EPSILON);
      const double bound = p->amplification(h) * max_in * kEps + std::abs(truth) * kEps;
      ASSERT_NEAR(static_cast<double>((*out)[static_cast<std::size_t>(h)][ch]), truth, bound)
          << "h " << h << " channel " << ch;
    }
}

// Degree 9 is not in the model: the fit must miss it (guards against a map that interpolates
// or a degree that is silently higher than 8).
TEST(Poly8, DoesNotReproduceDegree9) {
  const auto p = std::make_unique<Poly8Predictor>();
  Coeffs c{};
  c[9] = 1.0 / std::pow(kWindow * kSamplePeriodS, 9.0);
  const int h = kHorizon - 1;
  double pred = 0.0;
  for (int k = 0; k < kWindow; ++k) pred += p->weight(h, k) * poly(c, 9, time_of(k));
  const double truth = poly(c, 9, time_of(kWindow + h));
  EXPECT_GT(std::abs(pred - truth), 1e-3 * std::abs(truth));
}

TEST(Baselines, ReadyAfterFullWindowAndAgainAfterReset) {
  auto poly8 = std::make_unique<Poly8Predictor>();
  ConstVelPredictor const_vel;
  for (Predictor* p : {static_cast<Predictor*>(poly8.get()), static_cast<Predictor*>(&const_vel)}) {
    for (int i = 0; i < kWindow - 1; ++i) p->push(Sample{});
    EXPECT_FALSE(p->ready()) << p->name();
    p->push(Sample{});
    EXPECT_TRUE(p->ready()) << p->name();
    p->reset();
    EXPECT_FALSE(p->ready()) << p->name();
  }
}

TEST(ConstVel, RepeatsNewestVelocityAndPredictsZeroAcceleration) {
  ConstVelPredictor p;
  for (int i = 0; i < kWindow + 5; ++i) {
    const float f = static_cast<float>(i);
    p.push(Sample{0.01f * f, -0.02f * f, 0.5f, 3.0f, -4.0f, 5.0f});
  }
  ASSERT_TRUE(p.ready());
  Prediction out;
  for (auto& row : out) row.fill(99.0f);
  p.predict(kHorizon, out);
  const float last = static_cast<float>(kWindow + 4);
  for (int h = 0; h < kHorizon; ++h) {
    const Sample& r = out[static_cast<std::size_t>(h)];
    EXPECT_FLOAT_EQ(r[0], 0.01f * last);
    EXPECT_FLOAT_EQ(r[1], -0.02f * last);
    EXPECT_FLOAT_EQ(r[2], 0.5f);
    for (std::size_t c = 3; c < r.size(); ++c) EXPECT_EQ(r[c], 0.0f);
  }
  // Rows past the horizon are not written.
  EXPECT_EQ(out[kHorizon][0], 99.0f);
}

}  // namespace
}  // namespace tandem::est
