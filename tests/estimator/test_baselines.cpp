#include <gtest/gtest.h>

#include <array>
#include <cfloat>
#include <cmath>
#include <memory>
#include <utility>

#include "estimator/baselines.hpp"
#include "estimator/kalman.hpp"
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
  ConstAccelPredictor ca;
  KalmanCvPredictor kcv;
  KalmanCaPredictor kca;
  auto poly = std::make_unique<PolyPredictor>(2, 20);
  for (Predictor* p : {static_cast<Predictor*>(poly8.get()), static_cast<Predictor*>(&const_vel),
                       static_cast<Predictor*>(&ca), static_cast<Predictor*>(&kcv),
                       static_cast<Predictor*>(&kca), static_cast<Predictor*>(poly.get())}) {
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

// Motion with per-axis velocity v0 + a * t and acceleration a, sampled every period: what the
// constant-acceleration models describe exactly (a = 0: constant velocity).
struct Ramp {
  std::array<double, 3> v0_mps, a_mps2;
  Sample at(int k) const {
    Sample s{};
    for (std::size_t c = 0; c < 3; ++c) {
      s[c] = static_cast<float>(v0_mps[c] + a_mps2[c] * k * kSamplePeriodS);
      s[c + 3] = static_cast<float>(a_mps2[c]);
    }
    return s;
  }
};

// Pushes `n` samples of the ramp, predicts kMaxHorizon and checks every row against the
// continued ramp. The tolerance is float rounding of O(1) m/s values (inputs and outputs).
void expect_exact_on(Predictor& p, const Ramp& m, int n, bool predicts_accel) {
  for (int k = 0; k < n; ++k) p.push(m.at(k));
  ASSERT_TRUE(p.ready()) << p.name();
  auto out = std::make_unique<Prediction>();
  p.predict(kMaxHorizon, *out);
  for (int h = 0; h < kMaxHorizon; ++h) {
    const Sample want = m.at(n + h);
    const Sample& got = (*out)[static_cast<std::size_t>(h)];
    for (std::size_t c = 0; c < 3; ++c) {
      ASSERT_NEAR(got[c], want[c], 2e-6) << p.name() << " h " << h + 1 << " axis " << c;
      ASSERT_NEAR(got[c + 3], predicts_accel ? want[c + 3] : 0.0f, 2e-6)
          << p.name() << " h " << h + 1;
    }
  }
}

const Ramp kConstantVelocity{{0.4, -0.25, 0.05}, {0.0, 0.0, 0.0}};
const Ramp kConstantAcceleration{{0.4, -0.25, 0.05}, {0.8, -0.3, 0.1}};

TEST(ConstAccel, ExactOnConstantAccelerationAndConstantVelocity) {
  ConstAccelPredictor a;
  expect_exact_on(a, kConstantAcceleration, kWindow + 23, true);
  ConstAccelPredictor v;
  expect_exact_on(v, kConstantVelocity, kWindow, true);
}

TEST(KalmanCv, ExactOnConstantVelocityForAnyNoise) {
  for (const KalmanNoise& n : {KalmanNoise{}, KalmanNoise{1e3, 1e-8}, KalmanNoise{1e-4, 1e-2}}) {
    KalmanCvPredictor p(n);
    expect_exact_on(p, kConstantVelocity, kWindow + 11, false);
  }
}

TEST(KalmanCa, ExactOnConstantVelocityAndConstantAcceleration) {
  for (const KalmanNoise& n : {KalmanNoise{}, KalmanNoise{1.0, 1e-6}, KalmanNoise{1e-2, 1e-2}}) {
    KalmanCaPredictor v(n);
    expect_exact_on(v, kConstantVelocity, kWindow + 11, true);
    KalmanCaPredictor a(n);
    expect_exact_on(a, kConstantAcceleration, kWindow + 11, true);
  }
}

// A velocity model cannot follow a ramp: the CV filter lags it, so "exact" above is a property
// of the matching model, not of a filter that simply copies its input.
TEST(KalmanCv, LagsARamp) {
  // Steady-state lag a dt (1 - K) / K with K = 0.5 here: 4 mm/s.
  KalmanCvPredictor p(KalmanNoise{1e-2, 1e-4});
  for (int k = 0; k < kWindow; ++k) p.push(kConstantAcceleration.at(k));
  EXPECT_LT(p.velocity_mps(0),
            static_cast<double>(kConstantAcceleration.at(kWindow - 1)[0]) - 1e-3);
}

// The CV filter's variance converges to the steady state of its scalar Riccati equation,
// P = (P + q dt) r / (P + q dt + r), i.e. P^2 + q dt P - q dt r = 0.
TEST(KalmanCv, VarianceConvergesToTheRiccatiSteadyState) {
  const KalmanNoise n{0.5, 1e-4};
  KalmanCvPredictor p(n);
  for (int k = 0; k < 2000; ++k) p.push(kConstantVelocity.at(k));
  const double qd = n.q_psd * kSamplePeriodS;
  const double want = 0.5 * (-qd + std::sqrt(qd * qd + 4.0 * qd * n.r_var_mps2));
  for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(p.variance(axis), want, 1e-9 * want);
}

// On constant velocity plus white measurement noise both filters average the noise down: the
// filtered velocity is much closer to the truth than the last measurement typically is.
TEST(Kalman, FilterMeasurementNoise) {
  sim::Rng rng(3);
  const double sd = 0.01;
  KalmanCvPredictor cv(KalmanNoise{1e-6, sd * sd});
  KalmanCaPredictor ca(KalmanNoise{1e-6, sd * sd});
  for (int k = 0; k < 4 * kWindow; ++k) {
    Sample s = kConstantVelocity.at(k);
    for (std::size_t c = 0; c < 3; ++c) s[c] += static_cast<float>(rng.normal(0.0, sd));
    cv.push(s);
    ca.push(s);
  }
  for (int axis = 0; axis < 3; ++axis) {
    const double truth =
        static_cast<double>(kConstantVelocity.at(0)[static_cast<std::size_t>(axis)]);
    EXPECT_LT(std::abs(cv.velocity_mps(axis) - truth), 0.3 * sd) << axis;
    EXPECT_LT(std::abs(ca.velocity_mps(axis) - truth), 0.5 * sd) << axis;
  }
}

TEST(Kalman, DeterministicAndResetStartsOver) {
  KalmanCaPredictor a, b;
  auto pa = std::make_unique<Prediction>(), pb = std::make_unique<Prediction>();
  for (int k = 0; k < kWindow + 7; ++k) a.push(kConstantAcceleration.at(k + 1000));
  a.reset();
  for (int k = 0; k < kWindow; ++k) {
    a.push(Ramp{{0.1, 0.2, 0.3}, {1.0, 0.0, -1.0}}.at(k));
    b.push(Ramp{{0.1, 0.2, 0.3}, {1.0, 0.0, -1.0}}.at(k));
  }
  a.predict(kMaxHorizon, *pa);
  b.predict(kMaxHorizon, *pb);
  EXPECT_EQ(*pa, *pb);
}

// PolyPredictor with the paper's degree and span is Poly8 bit for bit; other degrees and spans
// reproduce their own polynomials from the newest span samples only.
TEST(Poly, PaperConfigurationIsPoly8) {
  auto a = std::make_unique<PolyPredictor>(Poly8Predictor::kDegree, kWindow);
  auto b = std::make_unique<Poly8Predictor>();
  auto pa = std::make_unique<Prediction>(), pb = std::make_unique<Prediction>();
  for (long t = 0; t < kWindow + 5; ++t) {
    Sample s{};
    for (std::size_t c = 0; c < s.size(); ++c)
      s[c] =
          static_cast<float>(std::sin(0.01 * static_cast<double>(t) * static_cast<double>(c + 1)));
    a->push(s);
    b->push(s);
  }
  a->predict(kMaxHorizon, *pa);
  b->predict(kMaxHorizon, *pb);
  EXPECT_EQ(*pa, *pb);
}

TEST(Poly, ReproducesItsDegreeFromTheNewestSpanOnly) {
  for (const auto& [degree, span] :
       {std::pair{0, 2}, std::pair{1, 10}, std::pair{2, 40}, std::pair{3, 75}}) {
    auto p = std::make_unique<PolyPredictor>(degree, span);
    EXPECT_EQ(p->degree(), degree);
    EXPECT_EQ(p->span_samples(), span);
    sim::Rng rng(static_cast<std::uint64_t>(degree + 1));
    const Coeffs c = random_coeffs(rng, 0.3);
    // Garbage before the span must not matter.
    for (int k = 0; k < kWindow; ++k) {
      Sample s{};
      const double y = k < kWindow - span ? 1e3 : poly(c, degree, time_of(k));
      for (std::size_t ch = 0; ch < s.size(); ++ch) s[ch] = static_cast<float>(y);
      p->push(s);
    }
    double max_in = 0.0;
    for (int k = kWindow - span; k < kWindow; ++k)
      max_in = std::max(max_in, std::abs(poly(c, degree, time_of(k))));
    auto out = std::make_unique<Prediction>();
    p->predict(kHorizon, *out);
    for (int h = 0; h < kHorizon; ++h) {
      const double truth = poly(c, degree, time_of(kWindow + h));
      constexpr double kEps = static_cast<double>(FLT_EPSILON);
      const double bound = p->amplification(h) * max_in * kEps + std::abs(truth) * kEps + 1e-12;
      ASSERT_NEAR(static_cast<double>((*out)[static_cast<std::size_t>(h)][0]), truth, bound)
          << "degree " << degree << " span " << span << " h " << h + 1;
    }
  }
}

TEST(Poly, ClampsImpossibleConfigurations) {
  const PolyPredictor p(5, 3);
  EXPECT_EQ(p.degree(), 5);
  EXPECT_EQ(p.span_samples(), 6);
  const PolyPredictor q(1, 10000);
  EXPECT_EQ(q.span_samples(), kWindow);
}

}  // namespace
}  // namespace tandem::est
