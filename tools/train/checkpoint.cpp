#include "tools/train/checkpoint.hpp"

#include <cstdio>

namespace tandem::train {
namespace {

// 2: adds 'setup' (start, frozen carriers, noise augmentation), checked on resume.
// 3: adds 'data' (TrainOptions::data_setup: sources, weights, hold-outs, scaler), checked too.
constexpr std::int64_t kVersion = 3;

torch::Tensor string_tensor(const std::string& s) {
  std::vector<std::int64_t> v(s.begin(), s.end());
  return torch::tensor(v, torch::kInt64);
}

std::string tensor_string(const torch::Tensor& t) {
  auto c = t.contiguous();
  std::string s;
  for (std::int64_t i = 0; i < c.numel(); ++i) s.push_back(static_cast<char>(c.data_ptr<std::int64_t>()[i]));
  return s;
}

torch::Tensor vec_tensor(const std::vector<float>& v) {
  return torch::from_blob(const_cast<float*>(v.data()), {static_cast<std::int64_t>(v.size())},
                          torch::kFloat32).clone();
}

std::vector<float> tensor_vec(const torch::Tensor& t) {
  auto c = t.contiguous().to(torch::kFloat32);
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

}  // namespace

bool save_checkpoint(const std::string& path, const TrainOptions& o, Net& net,
                     torch::optim::Adam& adam, at::Generator& gen, const CheckpointState& st,
                     const est::MlpWeights& best, std::string& error) {
  try {
    torch::serialize::OutputArchive ar;
    torch::serialize::OutputArchive net_ar, adam_ar;
    net->save(net_ar);
    adam.save(adam_ar);
    ar.write("net", net_ar);
    ar.write("adam", adam_ar);
    ar.write("version", torch::tensor({kVersion}));
    ar.write("method", torch::tensor({static_cast<std::int64_t>(o.method)}));
    ar.write("activation", torch::tensor({static_cast<std::int64_t>(o.activation)}));
    ar.write("setup", torch::tensor({static_cast<double>(o.init), o.freeze_linear ? 1.0 : 0.0,
                                     o.noisy_fraction, o.input_noise_mm}, torch::kFloat64));
    ar.write("data", string_tensor(o.data_setup));
    ar.write("counters", torch::tensor({static_cast<std::int64_t>(st.stage),
                                        static_cast<std::int64_t>(st.stage_batches),
                                        static_cast<std::int64_t>(st.total_batches),
                                        static_cast<std::int64_t>(st.below),
                                        static_cast<std::int64_t>(st.stages_converged),
                                        static_cast<std::int64_t>(st.one_step_converged)}));
    ar.write("reals", torch::tensor({st.elapsed_s, st.best_metric}, torch::kFloat64));
    ar.write("gen", gen.get_state());
    for (int l = 0; l < est::MlpWeights::kLayers; ++l) {
      ar.write("best_w" + std::to_string(l), vec_tensor(best.w[l]));
      ar.write("best_b" + std::to_string(l), vec_tensor(best.b[l]));
    }
    std::vector<double> hist;
    hist.reserve(st.history.size() * 4);
    for (const auto& p : st.history) {
      hist.insert(hist.end(), {static_cast<double>(p.batch), static_cast<double>(p.stage),
                               p.train_loss, p.val_loss});
    }
    ar.write("history", torch::tensor(hist, torch::kFloat64));
    const std::string tmp = path + ".tmp";
    ar.save_to(tmp);
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
      error = path + ": cannot rename " + tmp + " into place";
      return false;
    }
    return true;
  } catch (const std::exception& e) {
    error = path + ": cannot write checkpoint: " + e.what();
    return false;
  }
}

bool load_checkpoint(const std::string& path, const TrainOptions& o, Net& net,
                     torch::optim::Adam& adam, at::Generator& gen, CheckpointState& st,
                     est::MlpWeights& best, std::string& error) {
  try {
    torch::serialize::InputArchive ar;
    ar.load_from(path);
    // A fresh tensor per key: reading into an already-read tensor tries to resize its
    // (non-resizable) storage.
    auto get = [&ar](const std::string& key) {
      torch::Tensor out;
      ar.read(key, out);
      return out;
    };
    torch::Tensor t = get("version");
    if (t.item<std::int64_t>() != kVersion) {
      error = path + ": field 'version' is " + std::to_string(t.item<std::int64_t>()) +
              ", expected " + std::to_string(kVersion);
      return false;
    }
    t = get("method");
    if (t.item<std::int64_t>() != static_cast<std::int64_t>(o.method)) {
      error = path + ": field 'method' differs from --method (resume with the same method)";
      return false;
    }
    t = get("activation");
    if (t.item<std::int64_t>() != static_cast<std::int64_t>(o.activation)) {
      error = path + ": field 'activation' differs from --activation";
      return false;
    }
    // A different start, freezing or noise set-up would silently continue another experiment;
    // with frozen carriers it would also let Adam moments from unfrozen steps move them.
    t = get("setup").contiguous();
    const double* su = t.data_ptr<double>();
    if (su[0] != static_cast<double>(o.init) || su[1] != (o.freeze_linear ? 1.0 : 0.0) ||
        su[2] != o.noisy_fraction || su[3] != o.input_noise_mm) {
      error = path + ": field 'setup' (init, freeze-linear, noisy-fraction, input-noise-mm) "
              "differs from the options given (resume with the same ones)";
      return false;
    }
    // The same network trained on other sources or weights is another experiment.
    if (const std::string d = tensor_string(get("data")); d != o.data_setup) {
      error = path + ": field 'data' (sources, weights, held-out dyads, scaler) differs: the "
              "checkpoint has '" + d + "', the options give '" + o.data_setup + "'";
      return false;
    }
    torch::serialize::InputArchive net_ar, adam_ar;
    ar.read("net", net_ar);
    ar.read("adam", adam_ar);
    net->load(net_ar);
    adam.load(adam_ar);
    t = get("counters");
    auto c = t.contiguous();
    const auto* cv = c.data_ptr<std::int64_t>();
    st.stage = static_cast<int>(cv[0]);
    st.stage_batches = static_cast<long>(cv[1]);
    st.total_batches = static_cast<long>(cv[2]);
    st.below = static_cast<int>(cv[3]);
    st.stages_converged = static_cast<int>(cv[4]);
    st.one_step_converged = cv[5] != 0;
    t = get("reals");
    st.elapsed_s = t[0].item<double>();
    st.best_metric = t[1].item<double>();
    t = get("gen");
    gen.set_state(t);
    best.activation = o.activation;
    for (int l = 0; l < est::MlpWeights::kLayers; ++l) {
      t = get("best_w" + std::to_string(l));
      best.w[l] = tensor_vec(t);
      t = get("best_b" + std::to_string(l));
      best.b[l] = tensor_vec(t);
    }
    t = get("history");
    auto h = t.contiguous();
    st.history.clear();
    for (std::int64_t i = 0; i + 3 < h.numel(); i += 4) {
      const auto* p = h.data_ptr<double>() + i;
      st.history.push_back(LossPoint{static_cast<long>(p[0]), static_cast<int>(p[1]), p[2], p[3]});
    }
    return true;
  } catch (const std::exception& e) {
    error = path + ": cannot read checkpoint: " + e.what();
    return false;
  }
}

}  // namespace tandem::train
