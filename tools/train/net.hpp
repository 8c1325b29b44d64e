#pragma once
// Internal to tandem_train: the torch module and its conversion to/from est::MlpWeights.
#include <torch/torch.h>

#include "estimator/mlp_weights.hpp"
#include "tools/train/linear_init.hpp"
#include "tools/train/trainer.hpp"

namespace tandem::train {

struct NetImpl : torch::nn::Module {
  explicit NetImpl(est::Activation act);
  // x: [B, 900] z-scored window, position-major; returns [B, 6] z-scored next sample.
  torch::Tensor forward(torch::Tensor x);
  est::Activation activation;
  torch::nn::Linear l0{nullptr}, l1{nullptr}, l2{nullptr}, l3{nullptr};
};
TORCH_MODULE(Net);

// Starts the network at a known-good predictor instead of noise: 12 units of every hidden layer
// carry the newest sample through (relu(x) - relu(-x) = x; tanh units near the origin), the
// output copies it (persistence, i.e. constant velocity) or also adds a * dt to each velocity
// (constant acceleration). The other units start random with a small output weight, so
// training learns a correction to a sensible rollout rather than the identity from scratch.
// Init::linear: the carriers of layer 0 compute the whole linear prediction (+ and -), the
// output is their difference, so the network starts as `linear` exactly (relu only; without
// a fit, e.g. before a resume overwrites the weights, the carriers start as persistence).
void init_carriers(Net& net, Init init, const est::Scaler& scaler,
                   const LinearOneStep* linear = nullptr);

// Linear weights are [out, in] row-major, which is exactly MlpWeights' w[l][o * in + i].
void export_weights(Net& net, const est::Scaler& scaler, est::MlpWeights& out);
// False (with a message) when `w` has wrong sizes.
bool import_weights(const est::MlpWeights& w, Net& net, std::string& error);

// One iterated-prediction step on a [B, 150, 6] window: returns the [B, 6] prediction.
inline torch::Tensor predict_next(Net& net, const torch::Tensor& window) {
  return net->forward(window.reshape({window.size(0), -1}));
}

// Drops the oldest sample and appends `next` ([B, 6]).
inline torch::Tensor shift_in(const torch::Tensor& window, const torch::Tensor& next) {
  return torch::cat({window.narrow(1, 1, window.size(1) - 1), next.unsqueeze(1)}, 1);
}

}  // namespace tandem::train
