#pragma once
// predictor: oracle. Predicts the leader's true intent for the next steps, read from whatever
// knows it (the simulator's leader, through ReferenceVelocity): no predictor can do better, so
// a controller's result with it is the most any prediction could buy that controller. Simulation
// only; the firmware on a robot has no reference and refuses the setting at start-up. It
// becomes ready after est::kWindow samples, as the network does, so both start at the same tick.
// Row k is the intent (k + 1) * est::kSamplePeriodS ahead: the predictors' step, whatever the
// loop period.
#include "app/tick.hpp"
#include "estimator/predictor.hpp"

namespace tandem::app {

class OraclePredictor final : public est::Predictor {
 public:
  explicit OraclePredictor(const ReferenceVelocity& reference) : reference_(reference) {}
  const char* name() const override { return "oracle"; }
  void reset() override { pushed_ = 0; }
  void push(const est::Sample&) override {
    if (pushed_ < est::kWindow) ++pushed_;
  }
  bool ready() const override { return pushed_ >= est::kWindow; }
  void predict(int horizon, est::Prediction& out) override;

 private:
  const ReferenceVelocity& reference_;
  int pushed_ = 0;
};

}  // namespace tandem::app
