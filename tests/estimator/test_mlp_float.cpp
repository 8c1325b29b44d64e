#include "estimator/mlp_float.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "estimator/random_mlp.hpp"
#include "estimator/reference_model.hpp"

namespace tandem::est {
namespace {

std::vector<float> random_input(std::uint64_t seed) {
  sim::Rng rng(seed);
  std::vector<float> in(kInputs);
  for (auto& v : in) v = static_cast<float>(rng.normal());
  return in;
}

void expect_matches_reference(Activation act, double gain) {
  const MlpWeights w = testing::random_mlp(11, act, gain);
  const MlpFloat mlp(w);
  EXPECT_EQ(mlp.activation(), act);
  double worst = 0.0;
  for (std::uint64_t s = 0; s < 20; ++s) {
    const auto in = random_input(100 + s);
    const std::vector<double> in_d(in.begin(), in.end());
    double ref[kChannels];
    forward_reference(w, in_d.data(), ref);  // e1's double-precision network
    float out[kChannels];
    mlp.forward(in.data(), out);
    for (int c = 0; c < kChannels; ++c) {
      const double err = std::abs(static_cast<double>(out[c]) - ref[c]);
      worst = std::max(worst, err);
      // float32 sums of 900 and 100 terms of unit size: ~1e-6 absolute is the expected level.
      EXPECT_LT(err, 2e-5 * (1.0 + std::abs(ref[c]))) << "sample " << s << " channel " << c;
    }
  }
  ::testing::Test::RecordProperty("worst_abs_error", std::to_string(worst));
}

TEST(MlpFloat, ReluMatchesDoubleReference) { expect_matches_reference(Activation::relu, std::sqrt(2.0)); }
TEST(MlpFloat, TanhMatchesDoubleReference) { expect_matches_reference(Activation::tanh, 1.5); }

TEST(MlpFloat, ForwardIsLayer1PlusHead) {
  const MlpWeights w = testing::random_mlp(5, Activation::tanh, 1.0);
  const MlpFloat mlp(w);
  const auto in = random_input(7);
  float direct[kChannels];
  mlp.forward(in.data(), direct);
  // Split layer 1 into two runs of positions, as the reuse predictor does.
  alignas(32) float acc[MlpFloat::kRowsPad] = {};
  mlp.layer1_accumulate(0, 100, in.data(), acc);
  mlp.layer1_accumulate(100, 50, in.data() + 100 * kChannels, acc);
  float split[kChannels];
  mlp.head(acc, split);
  for (int c = 0; c < kChannels; ++c) EXPECT_EQ(direct[c], split[c]);
}

std::string construction_error(const MlpWeights& w) {
  try {
    const MlpFloat mlp(w);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(MlpFloat, RejectsWrongLayerSizeNamingTheField) {
  MlpWeights w = testing::random_mlp(1, Activation::relu, 1.0);
  w.w[1].pop_back();
  const std::string msg = construction_error(w);
  EXPECT_NE(msg.find("MlpWeights.w[1]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("10000"), std::string::npos) << msg;
  EXPECT_NE(msg.find("9999"), std::string::npos) << msg;
}

TEST(MlpFloat, RejectsWrongBiasSize) {
  MlpWeights w = testing::random_mlp(1, Activation::relu, 1.0);
  w.b[3].push_back(0.0f);
  EXPECT_NE(construction_error(w).find("MlpWeights.b[3]"), std::string::npos);
}

TEST(MlpFloat, RejectsNonFiniteWeight) {
  MlpWeights w = testing::random_mlp(1, Activation::relu, 1.0);
  w.w[0][1234] = std::nanf("");
  const std::string msg = construction_error(w);
  EXPECT_NE(msg.find("MlpWeights.w[0][1234]"), std::string::npos) << msg;
  w = testing::random_mlp(1, Activation::relu, 1.0);
  w.b[2][5] = INFINITY;
  EXPECT_NE(construction_error(w).find("MlpWeights.b[2][5]"), std::string::npos);
}

TEST(MlpFloat, RejectsUnknownActivation) {
  MlpWeights w = testing::random_mlp(1, Activation::relu, 1.0);
  w.activation = static_cast<Activation>(7);
  EXPECT_NE(construction_error(w).find("MlpWeights.activation"), std::string::npos);
}

}  // namespace
}  // namespace tandem::est
