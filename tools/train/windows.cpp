#include "tools/train/windows.hpp"

#include <algorithm>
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
  trial_len_.clear();
  src_offset_.clear();
  src_count_.clear();
  src_share_.clear();
  for (const auto& t : trials) {
    const auto n = static_cast<std::int64_t>(t.size());
    trial_len_.push_back(n);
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

bool WindowSet::set_sources(const std::vector<int>& trial_source, const std::vector<double>& share,
                            bool require_all, const char* what, std::string& error) {
  if (trial_source.size() != trial_len_.size()) {
    error = std::string(what) + " set: " + std::to_string(trial_source.size()) +
            " trial sources for " + std::to_string(trial_len_.size()) + " trials";
    return false;
  }
  const std::size_t n_src = share.size();
  std::vector<std::vector<std::int64_t>> by_src(n_src);
  std::int64_t base = 0;
  for (std::size_t t = 0; t < trial_len_.size(); ++t) {
    const int s = trial_source[t];
    if (s < 0 || static_cast<std::size_t>(s) >= n_src) {
      error = std::string(what) + " set: trial " + std::to_string(t) + " has source " +
              std::to_string(s) + ", expected 0.." + std::to_string(n_src - 1);
      return false;
    }
    for (std::int64_t k = 0; k + length_ <= trial_len_[t]; ++k) {
      by_src[static_cast<std::size_t>(s)].push_back(base + k);
    }
    base += trial_len_[t];
  }
  std::vector<std::int64_t> starts;
  double total_share = 0.0;
  src_offset_.assign(n_src, 0);
  src_count_.assign(n_src, 0);
  for (std::size_t s = 0; s < n_src; ++s) {
    if (by_src[s].empty() && require_all) {
      error = std::string(what) + " set: source " + std::to_string(s) + " has no trial with the " +
              std::to_string(length_) + " samples a window plus its targets need";
      return false;
    }
    src_offset_[s] = static_cast<long>(starts.size());
    src_count_[s] = static_cast<long>(by_src[s].size());
    starts.insert(starts.end(), by_src[s].begin(), by_src[s].end());
    if (!by_src[s].empty()) total_share += share[s];
  }
  src_share_.assign(n_src, 0.0);
  for (std::size_t s = 0; s < n_src; ++s) {
    if (src_count_[s] > 0) src_share_[s] = share[s] / total_share;
  }
  starts_ = torch::from_blob(starts.data(), {static_cast<std::int64_t>(starts.size())},
                             torch::kInt64).clone();
  share_t_ = torch::tensor(src_share_, torch::kFloat64);
  offset_t_ = torch::tensor(std::vector<std::int64_t>(src_offset_.begin(), src_offset_.end()), torch::kInt64);
  count_t_ = torch::tensor(std::vector<std::int64_t>(src_count_.begin(), src_count_.end()), torch::kInt64);
  return true;
}

torch::Tensor WindowSet::sample_starts(int batch, at::Generator& gen) const {
  if (src_share_.empty()) {
    auto pick = torch::randint(size(), {batch}, gen, torch::kInt64);
    return starts_.index_select(0, pick);
  }
  // A source by share, then a window uniformly within it.
  auto src = torch::multinomial(share_t_, batch, /*replacement=*/true, gen);
  auto count = count_t_.index_select(0, src);
  auto u = torch::rand({batch}, gen, torch::kFloat64);
  auto within = torch::minimum((u * count.to(torch::kFloat64)).floor().to(torch::kInt64), count - 1);
  return starts_.index_select(0, offset_t_.index_select(0, src) + within);
}

Seqs WindowSet::sample(int batch, at::Generator& gen, double noisy_fraction) const {
  const auto starts = sample_starts(batch, gen);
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
  if (!src_share_.empty()) {
    std::vector<torch::Tensor> parts;
    for (std::size_t s = 0; s < src_share_.size(); ++s) {
      if (src_count_[s] == 0) continue;
      const long want = std::max(1L, std::lround(src_share_[s] * count));
      const long n = std::min(want, src_count_[s]);
      auto pick = torch::randperm(src_count_[s], gen, torch::kInt64).narrow(0, 0, n) + src_offset_[s];
      parts.push_back(starts_.index_select(0, pick));
    }
    return torch::cat(parts);
  }
  auto pick = torch::randperm(size(), gen, torch::kInt64);
  const long n = std::min<long>(count, size());
  return starts_.index_select(0, pick.narrow(0, 0, n));
}

torch::Tensor WindowSet::strided_starts(long stride) const {
  return starts_.slice(0, 0, size(), std::max(1L, stride)).clone();
}

}  // namespace tandem::train
