#include "app/predictor_factory.hpp"

#include "estimator/baselines.hpp"
#include "estimator/iterated_predictor.hpp"
#include "estimator/model_file.hpp"
#include "estimator/reference_model.hpp"

namespace tandem::app {

bool make_predictor(const ModelConfig& model, PredictorBundle& out, std::string& error) {
  out = PredictorBundle{};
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

}  // namespace tandem::app
