#include "tools/train/net.hpp"

#include <string>

namespace tandem::train {

NetImpl::NetImpl(est::Activation act) : activation(act) {
  const auto& s = est::MlpWeights::kSizes;
  l0 = register_module("l0", torch::nn::Linear(s[0], s[1]));
  l1 = register_module("l1", torch::nn::Linear(s[1], s[2]));
  l2 = register_module("l2", torch::nn::Linear(s[2], s[3]));
  l3 = register_module("l3", torch::nn::Linear(s[3], s[4]));
}

torch::Tensor NetImpl::forward(torch::Tensor x) {
  auto act = [this](const torch::Tensor& t) {
    return activation == est::Activation::tanh ? torch::tanh(t) : torch::relu(t);
  };
  x = act(l0->forward(x));
  x = act(l1->forward(x));
  x = act(l2->forward(x));
  return l3->forward(x);
}

namespace {
torch::nn::Linear& layer(Net& net, int l) {
  switch (l) {
    case 0: return net->l0;
    case 1: return net->l1;
    case 2: return net->l2;
    default: return net->l3;
  }
}
}  // namespace

void export_weights(Net& net, const est::Scaler& scaler, est::MlpWeights& out) {
  torch::NoGradGuard ng;
  out.activation = net->activation;
  out.scaler = scaler;
  for (int l = 0; l < est::MlpWeights::kLayers; ++l) {
    auto w = layer(net, l)->weight.detach().contiguous().to(torch::kFloat32);
    auto b = layer(net, l)->bias.detach().contiguous().to(torch::kFloat32);
    out.w[l].assign(w.data_ptr<float>(), w.data_ptr<float>() + w.numel());
    out.b[l].assign(b.data_ptr<float>(), b.data_ptr<float>() + b.numel());
  }
}

bool import_weights(const est::MlpWeights& w, Net& net, std::string& error) {
  torch::NoGradGuard ng;
  const auto& s = est::MlpWeights::kSizes;
  for (int l = 0; l < est::MlpWeights::kLayers; ++l) {
    const auto want_w = static_cast<std::size_t>(s[l + 1]) * static_cast<std::size_t>(s[l]);
    if (w.w[l].size() != want_w || w.b[l].size() != static_cast<std::size_t>(s[l + 1])) {
      error = "weights: layer " + std::to_string(l) + " has " + std::to_string(w.w[l].size()) +
              " weights and " + std::to_string(w.b[l].size()) + " biases, expected " +
              std::to_string(want_w) + " and " + std::to_string(s[l + 1]);
      return false;
    }
    auto wt = torch::from_blob(const_cast<float*>(w.w[l].data()), {s[l + 1], s[l]},
                               torch::kFloat32);
    auto bt = torch::from_blob(const_cast<float*>(w.b[l].data()), {s[l + 1]}, torch::kFloat32);
    layer(net, l)->weight.copy_(wt);
    layer(net, l)->bias.copy_(bt);
  }
  net->activation = w.activation;
  return true;
}

}  // namespace tandem::train
