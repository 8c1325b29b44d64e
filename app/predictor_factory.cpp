#include "app/predictor_factory.hpp"

#include "app/oracle_predictor.hpp"
#include "estimator/baselines.hpp"
#include "estimator/iterated_predictor.hpp"
#include "estimator/model_file.hpp"
#include "estimator/reference_model.hpp"

namespace tandem::app {

namespace {

bool make_unguarded(const ModelConfig& model, PredictorBundle& out, std::string& error) {
  if (model.predictor == PredictorKind::constant_velocity) {
    out.predictor = std::make_unique<est::ConstVelPredictor>();
    out.model_description = "constant-velocity baseline";
    return true;
  }
  if (model.predictor == PredictorKind::poly8) {
    out.predictor = std::make_unique<est::Poly8Predictor>();
    out.model_description = "poly-8 baseline";
    return true;
  }
  est::ModelFile file;
  if (model.path.empty()) {
    file = est::make_reference_model(est::ReferenceOptions{});
    out.model_description = "built-in reference model (untrained)";
  } else {
    est::ModelLoad loaded = est::load_model(model.path);
    if (!loaded) {
      error = loaded.error;
      return false;
    }
    file = std::move(*loaded.model);
    out.model_description = model.path;
  }
  if (model.predictor == PredictorKind::fixed_mlp) {
    out.fixed_net = std::make_unique<est::FixedMlp>();
    const std::string e = out.fixed_net->init(file);
    if (!e.empty()) {
      error = out.model_description + ": " + e;
      return false;
    }
    auto fixed = std::make_unique<est::FixedIteratedPredictor>(*out.fixed_net);
    out.fixed_saturation = &fixed->saturation();
    out.predictor = std::move(fixed);
    return true;
  }
  try {
    out.predictor = std::make_unique<est::FloatIteratedPredictor>(file.weights);
  } catch (const std::exception& ex) {
    error = out.model_description + ": " + ex.what();
    return false;
  }
  return true;
}

}  // namespace

bool make_predictor(const ModelConfig& model, PredictorBundle& out, std::string& error,
                    const ReferenceVelocity* reference) {
  out = PredictorBundle{};
  if (model.predictor == PredictorKind::oracle) {
    if (reference == nullptr) {
      error =
          "model.predictor: oracle reads the leader's true future intent, which only the "
          "simulation backend knows; expected float, fixed, constant_velocity or poly8";
      return false;
    }
    out.predictor = std::make_unique<OraclePredictor>(*reference);
    out.model_description = "oracle (the simulated leader's true future intent)";
    return true;
  }
  if (!make_unguarded(model, out, error)) return false;
  if (!model.guard.enabled || model.predictor == PredictorKind::constant_velocity) return true;
  if (const std::string e = est::validate(model.guard); !e.empty()) {
    error = "model.guard." + e;
    return false;
  }
  auto guarded = std::make_unique<est::GuardedPredictor>(std::move(out.predictor), model.guard);
  out.guard = guarded.get();
  out.predictor = std::move(guarded);
  out.model_description += " (guarded against constant velocity)";
  return true;
}

}  // namespace tandem::app
