#include "tools/train/windows.hpp"

#include <cmath>

namespace tandem::train {
namespace {

// All trials z-scored into one [N, 6] tensor; false (with message) on a non-finite value.
bool flatten(const std::vector<Series>& trials, const est::Scaler& scaler, const char* what,
             torch::Tensor& out, std::string& error) {
  std::size_t total = 0;
  for (const auto& t : trials) total += t.size();
  std::vector<float> flat;
  flat.reserve(total * est::kChannels);
  for (std::size_t ti = 0; ti < trials.size(); ++ti) {
    const auto& t = trials[ti];
    for (std::size_t i = 0; i < t.size(); ++i) {
      for (std::size_t c = 0; c < est::kChannels; ++c) {
        const float v = t[i][c];
        if (!std::isfinite(v)) {
          error = std::string(what) + " trial " + std::to_string(ti) + " sample " +
                  std::to_string(i) + " channel " + std::to_string(c) + ": not finite";
          return false;
        }
        flat.push_back((v - scaler.mean[c]) / scaler.std[c]);
      }
    }
  }
  out = torch::from_blob(flat.data(), {static_cast<std::int64_t>(total), est::kChannels},
                         torch::kFloat32).clone();
  return true;
}

}  // namespace

bool WindowSet::build(const std::vector<Series>& trials, const est::Scaler& scaler, int future,
                      const char* what, std::string& error, const std::vector<Series>* noisy) {
  length_ = est::kWindow + future;
  for (int c = 0; c < est::kChannels; ++c) {
    if (!(scaler.std[static_cast<std::size_t>(c)] > 0.0f)) {
      error = std::string("scaler: std of channel ") + std::to_string(c) +
              " is not > 0 (expected a scaler fitted on the training dyads)";
      return false;
    }
  }
  if (!flatten(trials, scaler, what, data_, error)) return false;
  noisy_ = torch::Tensor();
  if (noisy != nullptr && !noisy->empty()) {
    bool same = noisy->size() == trials.size();
    for (std::size_t i = 0; same && i < trials.size(); ++i) same = (*noisy)[i].size() == trials[i].size();
    if (!same) {
      error = std::string(what) + " set: the noisy copy does not have the same trials and lengths";
      return false;
    }
    const std::string noisy_what = std::string(what) + " (noisy)";
    if (!flatten(*noisy, scaler, noisy_what.c_str(), noisy_, error)) return false;
  }
  std::vector<std::int64_t> starts;
  std::int64_t base = 0;
  for (const auto& t : trials) {
    const auto n = static_cast<std::int64_t>(t.size());
    for (std::int64_t s = 0; s + length_ <= n; ++s) starts.push_back(base + s);
    base += n;
  }
  if (starts.empty()) {
    error = std::string(what) + " set: no trial has the " + std::to_string(length_) +
            " samples a window plus its targets need (" + std::to_string(trials.size()) +
            " trials)";
    return false;
  }
  starts_ = torch::from_blob(starts.data(), {static_cast<std::int64_t>(starts.size())},
                             torch::kInt64).clone();
  offsets_ = torch::arange(length_, torch::kInt64);
  return true;
}

torch::Tensor WindowSet::gather(const torch::Tensor& starts) const { return gather(starts, data_); }

torch::Tensor WindowSet::gather(const torch::Tensor& starts, const torch::Tensor& from) const {
  auto idx = (starts.unsqueeze(1) + offsets_.unsqueeze(0)).reshape({-1});
  return from.index_select(0, idx).view({starts.size(0), length_, est::kChannels});
}

Seqs WindowSet::sample(int batch, at::Generator& gen, double noisy_fraction) const {
  auto pick = torch::randint(size(), {batch}, gen, torch::kInt64);
  const auto starts = starts_.index_select(0, pick);
  Seqs out;
  out.target = gather(starts);
  out.input = out.target;
  if (noisy_.defined() && noisy_fraction > 0.0) {
    auto use = (torch::rand({batch}, gen) < noisy_fraction).view({batch, 1, 1});
    out.input = torch::where(use, gather(starts, noisy_), out.target);
  }
  return out;
}

torch::Tensor WindowSet::fixed_starts(int count, std::uint64_t seed) const {
  auto gen = at::detail::createCPUGenerator(seed);
  auto pick = torch::randperm(size(), gen, torch::kInt64);
  const long n = std::min<long>(count, size());
  return starts_.index_select(0, pick.narrow(0, 0, n));
}

}  // namespace tandem::train
