#include "app/oracle_predictor.hpp"

namespace tandem::app {

void OraclePredictor::predict(int horizon, est::Prediction& out) {
  if (horizon > est::kMaxHorizon) horizon = est::kMaxHorizon;
  for (int k = 0; k < horizon; ++k) {
    out[static_cast<std::size_t>(k)] = reference_.intent_ahead((k + 1) * est::kSamplePeriodS);
  }
}

}  // namespace tandem::app
