#pragma once
// Internal to tandem_train: every trial z-scored into one [N, 6] tensor, and the start index of
// each window that has `future` true samples after its 150 history samples, so a random batch
// is one index_select.
#include <torch/torch.h>

#include <string>
#include <vector>

#include "tools/train/trainer.hpp"

namespace tandem::train {

// A batch: what the network is fed (measured, or for some rows the noisy copy) and what it
// must predict (always measured); both [B, kWindow + future, 6].
struct Seqs {
  torch::Tensor input;
  torch::Tensor target;
};

class WindowSet {
 public:
  // Trials shorter than kWindow + future are skipped. False (with message) if no window fits.
  // `noisy`, when given and not empty, is the same trials seen by noisier sensors.
  bool build(const std::vector<Series>& trials, const est::Scaler& scaler, int future,
             const char* what, std::string& error, const std::vector<Series>* noisy = nullptr);
  // Several sources: each trial's source and each source's share. sample() then draws a
  // source by share and a window uniformly within it; fixed_starts takes share * count windows
  // from each. Sources without windows here (e.g. train-only ones in a validation set) drop
  // out and the others' shares are renormalised; with `require_all` that is an error instead.
  bool set_sources(const std::vector<int>& trial_source, const std::vector<double>& share,
                   bool require_all, const char* what, std::string& error);
  // The windows per source after set_sources (empty before).
  const std::vector<long>& source_windows() const { return src_count_; }
  long size() const { return starts_.size(0); }
  int length() const { return length_; }
  // [B, kWindow + future, 6]: history then the true samples that follow.
  // Each row's input comes from the noisy copy with probability noisy_fraction (if there is one).
  Seqs sample(int batch, at::Generator& gen, double noisy_fraction = 0.0) const;
  // The window starts sample() would use: rows of the flattened trials, in trial order.
  torch::Tensor sample_starts(int batch, at::Generator& gen) const;
  torch::Tensor gather(const torch::Tensor& starts) const;
  // `count` distinct-ish windows spread over the set, fixed by `seed` (for metrics).
  torch::Tensor fixed_starts(int count, std::uint64_t seed) const;
  // Every `stride`-th window, in the order sample() indexes them (the paper's cache).
  torch::Tensor strided_starts(long stride) const;

 private:
  torch::Tensor gather(const torch::Tensor& starts, const torch::Tensor& from) const;
  torch::Tensor data_;    // [N, 6] float, z-scored
  torch::Tensor noisy_;   // [N, 6] or undefined
  torch::Tensor starts_;  // [W] int64
  torch::Tensor offsets_; // [L] int64: 0..length-1
  int length_ = 0;
  std::vector<std::int64_t> trial_len_;  // samples of each trial, in build order
  // set_sources: starts_ regrouped by source; source s owns starts_[src_offset_[s] ..
  // + src_count_[s]) and is drawn with probability src_share_[s].
  std::vector<long> src_offset_, src_count_;
  std::vector<double> src_share_;
  torch::Tensor share_t_, offset_t_, count_t_;
};

}  // namespace tandem::train
