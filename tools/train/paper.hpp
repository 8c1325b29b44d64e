#pragma once
// Internal to tandem_train: the paper's iterated prediction (TrainOptions::paper). Predictions
// of the current network are made once per stage and reused by all of that stage's batches,
// instead of being regenerated for every batch as the shipped engel stages do.
#include <torch/torch.h>

#include "tools/train/net.hpp"
#include "tools/train/windows.hpp"

namespace tandem::train {

struct Batch {
  torch::Tensor input;   // [B, 900]
  torch::Tensor target;  // [B, 6]
};

// Stage k's windows: each cached window started at `starts[i]` and was rolled k steps, so it now
// spans samples k .. k + 149 of its sequence; only the newest min(k, 150) of them are the
// network's (the older ones are measured and re-read from the WindowSet when a batch is made).
// Storing only those keeps the cache at windows * min(k, 150) * 6 floats (50 MB for the
// synthetic study's 13 862 windows at k >= 150) instead of a whole 900-float window per entry.
struct PredictionCache {
  int k = 0;
  torch::Tensor starts;     // [W] int64: rows of the WindowSet's flattened trials
  torch::Tensor predicted;  // [W, min(k, 150), 6] z units
  int steps_rolled = 0;     // forward passes made per window while building it (== k)
};

// Rolls `net` k steps from every window in `starts` (no gradient, in chunks). The set's windows
// must have at least k + 1 samples after their history.
PredictionCache build_prediction_cache(Net& net, const WindowSet& set, const torch::Tensor& starts,
                                       int k);

// The cached windows `rows` as the network sees them ([n, 900]) and their targets, the
// measured sample after them ([n, 6]).
Batch cached_windows(const WindowSet& set, const PredictionCache& cache, const torch::Tensor& rows);

// round(mix * batch) rows drawn uniformly from the cache, the rest original one-step windows
// (history and the measured next sample) drawn as WindowSet::sample draws them. A stage-0
// cache (k = 0) gives only original windows.
Batch paper_batch(const WindowSet& set, const PredictionCache& cache, int batch, double mix,
                  at::Generator& gen);

// Squared error with per-channel weights [6]: the mean over rows and channels (shipped) or the
// sum (the paper's), which is rows * 6 times the mean.
torch::Tensor batch_loss(const torch::Tensor& pred, const torch::Tensor& target,
                         const torch::Tensor& channel_w, Loss loss);

}  // namespace tandem::train
