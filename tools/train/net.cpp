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

void init_carriers(Net& net, Init init, const est::Scaler& scaler, const LinearOneStep* linear) {
  if (init == Init::random) return;
  torch::NoGradGuard ng;
  // tanh is only linear near 0: carriers see x * kTanhIn and the output undoes it.
  const bool tanh = net->activation == est::Activation::tanh;
  const float in_gain = tanh ? 0.1f : 1.0f;
  const int newest = (est::kWindow - 1) * est::kChannels;
  auto w0 = net->l0->weight;
  w0.narrow(0, 0, kCarrierUnits).zero_();
  net->l0->bias.narrow(0, 0, kCarrierUnits).zero_();
  if (init == Init::linear && linear != nullptr && !linear->w.empty()) {
    auto lw = torch::from_blob(const_cast<float*>(linear->w.data()), {est::kChannels, est::kInputs},
                               torch::kFloat32);
    auto lb = torch::from_blob(const_cast<float*>(linear->b.data()), {est::kChannels},
                               torch::kFloat32);
    for (int c = 0; c < est::kChannels; ++c) {
      w0[2 * c].copy_(lw[c] * in_gain);
      w0[2 * c + 1].copy_(lw[c] * -in_gain);
      net->l0->bias[2 * c] = lb[c] * in_gain;
      net->l0->bias[2 * c + 1] = lb[c] * -in_gain;
    }
  } else {
    for (int c = 0; c < est::kChannels; ++c) {
      w0[2 * c][newest + c] = in_gain;
      w0[2 * c + 1][newest + c] = -in_gain;
    }
  }
  for (torch::nn::Linear* l : {&net->l1, &net->l2}) {
    auto w = (*l)->weight;
    w.narrow(0, 0, kCarrierUnits).zero_();
    (*l)->bias.narrow(0, 0, kCarrierUnits).zero_();
    for (int u = 0; u < kCarrierUnits; ++u) w[u][u] = 1.0f;
  }
  auto w3 = net->l3->weight;
  // The linear start is exact (the other units' outputs start at 0; gradients reach their
  // input weights once the output weights move); the simpler starts keep a little randomness.
  w3.mul_(init == Init::linear ? 0.0 : 0.01);
  net->l3->bias.zero_();
  // relu carriers are x+ and x-; tanh carriers are tanh(gain x) and tanh(-gain x), and
  // (tanh(g x) - tanh(-g x)) / 2 ~ g x.
  const float out_gain = tanh ? 0.5f / in_gain : 1.0f;
  for (int c = 0; c < est::kChannels; ++c) {
    w3[c].narrow(0, 0, kCarrierUnits).zero_();
    w3[c][2 * c] = out_gain;
    w3[c][2 * c + 1] = -out_gain;
  }
  if (init == Init::const_accel) {
    for (int c = 0; c < 3; ++c) {
      // z_v' = z_v + dt * a / std_v = z_v + dt * (z_a * std_a + mean_a) / std_v
      const double k = est::kSamplePeriodS * scaler.std[c + 3] / scaler.std[c];
      w3[c][2 * (c + 3)] = static_cast<float>(k * out_gain);
      w3[c][2 * (c + 3) + 1] = static_cast<float>(-k * out_gain);
      net->l3->bias[c] = static_cast<float>(est::kSamplePeriodS * scaler.mean[c + 3] / scaler.std[c]);
    }
  }
}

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
