// predictor: oracle (app/oracle_predictor.hpp): the leader's true future intent, simulation only.
#include <gtest/gtest.h>

#include <string>

#include "app/config.hpp"
#include "app/oracle_predictor.hpp"
#include "app/predictor_factory.hpp"
#include "app/system.hpp"

namespace tandem::app {
namespace {

// A leader whose intent is known in closed form: vx = t, vy = -2 t, accelerations 1, -2.
class RampLeader final : public ReferenceVelocity {
 public:
  ctrl::Vec3 velocity_mps() const override { return {now_s, -2.0 * now_s, 0.0}; }
  InBase in_base_frame() const override { return {}; }
  InteractionTruth truth() const override { return {}; }
  est::Sample intent_ahead(double ahead_s) const override {
    const double t = now_s + ahead_s;
    return {static_cast<float>(t), static_cast<float>(-2.0 * t), 0.0f, 1.0f, -2.0f, 0.0f};
  }
  double now_s = 3.0;
};

TEST(Oracle, PredictsTheLeadersIntentAtEveryStepAhead) {
  RampLeader leader;
  OraclePredictor oracle(leader);
  EXPECT_STREQ(oracle.name(), "oracle");
  for (int k = 0; k < est::kWindow; ++k) {
    EXPECT_FALSE(oracle.ready()) << k;  // starts when the network would, not before
    oracle.push(est::Sample{});
  }
  ASSERT_TRUE(oracle.ready());
  est::Prediction p{};
  oracle.predict(est::kHorizon, p);
  for (int k = 0; k < est::kHorizon; ++k) {
    const double t = 3.0 + (k + 1) * est::kSamplePeriodS;
    EXPECT_FLOAT_EQ(p[static_cast<std::size_t>(k)][0], static_cast<float>(t)) << k;
    EXPECT_FLOAT_EQ(p[static_cast<std::size_t>(k)][1], static_cast<float>(-2.0 * t)) << k;
    EXPECT_FLOAT_EQ(p[static_cast<std::size_t>(k)][4], -2.0f) << k;
  }
  EXPECT_EQ(p[est::kHorizon][0], 0.0f);  // rows beyond the asked horizon are not written
  oracle.reset();
  EXPECT_FALSE(oracle.ready());
}

TEST(Oracle, RefusedWithoutTheSimulatedLeader) {
  ModelConfig m;
  m.predictor = PredictorKind::oracle;
  PredictorBundle b;
  std::string error;
  EXPECT_FALSE(make_predictor(m, b, error));
  EXPECT_NE(error.find("model.predictor: oracle"), std::string::npos) << error;
  RampLeader leader;
  ASSERT_TRUE(make_predictor(m, b, error, &leader)) << error;
  EXPECT_STREQ(b.predictor->name(), "oracle");  // never behind the guard
  EXPECT_EQ(b.guard, nullptr);

  // The firmware on the CAN backend names the file and the field.
  ConfigResult r = load_config_file("config/vcan.yaml");
  ASSERT_TRUE(r.ok()) << r.errors[0];
  r.config.model.predictor = PredictorKind::oracle;
  std::string e;
  EXPECT_EQ(System::create(r.config, false, e), nullptr);
  EXPECT_NE(e.find("config/vcan.yaml: 'model.predictor': oracle"), std::string::npos) << e;
  EXPECT_NE(e.find("backend socketcan has none"), std::string::npos) << e;
}

TEST(Oracle, ReadFromTheConfig) {
  const auto r = load_config_string("model:\n  predictor: oracle\n", "t.yaml");
  ASSERT_TRUE(r.ok()) << r.errors[0];
  EXPECT_EQ(r.config.model.predictor, PredictorKind::oracle);
  EXPECT_STREQ(to_string(PredictorKind::oracle), "oracle");
}

}  // namespace
}  // namespace tandem::app
