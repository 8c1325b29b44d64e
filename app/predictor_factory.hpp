#pragma once
#include <memory>
#include <string>

#include "app/config.hpp"
#include "app/tick.hpp"
#include "estimator/guarded_predictor.hpp"
#include "estimator/mlp_fixed.hpp"
#include "estimator/predictor.hpp"

namespace tandem::app {

// The configured predictor and whatever it borrows (the fixed-point network must outlive it).
struct PredictorBundle {
  std::unique_ptr<est::FixedMlp> fixed_net;
  std::unique_ptr<est::Predictor> predictor;
  std::string model_description;  // "config/models/default.tdm" or "built-in reference model"
  // The run-time guard `predictor` is (model.guard.enabled), else null; owned by `predictor`.
  const est::GuardedPredictor* guard = nullptr;
  // Fixed-point predictor only (else null): its clamp counters since reset(), for the log.
  const est::SaturationCounts* fixed_saturation = nullptr;
};

// Start-up only. model.path empty = the estimator's deterministic reference model (a stand-in
// until a trained model is shipped); errors name the file and field. Every predictor but
// constant velocity and the oracle is wrapped in the guard when model.guard.enabled.
// `reference`: what knows the leader's intent (the simulation backend), else null; the oracle
// predictor needs it and is refused without it.
bool make_predictor(const ModelConfig& model, PredictorBundle& out, std::string& error,
                    const ReferenceVelocity* reference = nullptr);

}  // namespace tandem::app
