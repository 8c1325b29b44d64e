#include "tools/train/paper.hpp"

#include <algorithm>
#include <cmath>

namespace tandem::train {

TrainOptions paper_options(TrainOptions o) {
  o.paper = true;
  o.method = Method::engel;
  o.init = Init::random;
  o.freeze_linear = false;
  o.noisy_fraction = 0.0;
  o.input_noise_mm = 0.0;
  o.loss = Loss::sum;
  o.accel_weight = 1.0;
  o.depth_up_to_k = false;
  o.min_stage_batches = 0;
  o.max_stage = kPaperMaxStage;
  return o;
}

Flatness flatness(const std::vector<double>& mse_by_h) {
  Flatness f;
  if (mse_by_h.size() < 2) return f;
  if (std::any_of(mse_by_h.begin(), mse_by_h.end(), [](double v) { return !(v > 0.0); })) return f;
  const auto [lo, hi] = std::minmax_element(mse_by_h.begin(), mse_by_h.end());
  f.max_over_min = *hi / *lo;
  f.last_over_first = mse_by_h.back() / mse_by_h.front();
  double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0;
  const double n = static_cast<double>(mse_by_h.size());
  for (std::size_t i = 0; i < mse_by_h.size(); ++i) {
    const double x = std::log(static_cast<double>(i + 1));
    const double y = std::log(mse_by_h[i]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  f.loglog_slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return f;
}

PredictionCache build_prediction_cache(Net& net, const WindowSet& set, const torch::Tensor& starts,
                                       int k) {
  torch::NoGradGuard ng;
  PredictionCache c;
  c.k = k;
  c.starts = starts;
  const long keep = std::min(k, est::kWindow);
  // Chunks keep the gathered sequences (windows * (150 + future) * 6 floats) small.
  constexpr long kChunk = 1024;
  std::vector<torch::Tensor> parts;
  int steps = 0;
  for (long s0 = 0; s0 < starts.size(0); s0 += kChunk) {
    const long n = std::min(kChunk, starts.size(0) - s0);
    auto window = set.gather(starts.narrow(0, s0, n)).narrow(1, 0, est::kWindow);
    steps = 0;
    for (int t = 0; t < k; ++t, ++steps) window = shift_in(window, predict_next(net, window));
    parts.push_back(window.narrow(1, est::kWindow - keep, keep).clone());
  }
  c.steps_rolled = steps;
  c.predicted = parts.empty() ? torch::zeros({0, keep, est::kChannels}) : torch::cat(parts, 0);
  return c;
}

Batch cached_windows(const WindowSet& set, const PredictionCache& cache,
                     const torch::Tensor& rows) {
  const long n = rows.size(0);
  auto seq = set.gather(cache.starts.index_select(0, rows));
  const long keep = cache.predicted.size(1);
  auto measured = seq.narrow(1, cache.k, est::kWindow - keep);
  auto window = torch::cat({measured, cache.predicted.index_select(0, rows)}, 1);
  return Batch{window.reshape({n, -1}), seq.select(1, est::kWindow + cache.k)};
}

Batch paper_batch(const WindowSet& set, const PredictionCache& cache, int batch, double mix,
                  at::Generator& gen) {
  const long n_pred =
      cache.k == 0 || cache.starts.size(0) == 0 ? 0 : std::lround(mix * static_cast<double>(batch));
  const long n_orig = batch - n_pred;
  std::vector<torch::Tensor> in, target;
  if (n_pred > 0) {
    auto rows = torch::randint(cache.starts.size(0), {n_pred}, gen, torch::kInt64);
    Batch b = cached_windows(set, cache, rows);
    in.push_back(b.input);
    target.push_back(b.target);
  }
  if (n_orig > 0) {
    auto seq = set.gather(set.sample_starts(static_cast<int>(n_orig), gen));
    in.push_back(seq.narrow(1, 0, est::kWindow).reshape({n_orig, -1}));
    target.push_back(seq.select(1, est::kWindow));
  }
  return Batch{torch::cat(in, 0), torch::cat(target, 0)};
}

torch::Tensor batch_loss(const torch::Tensor& pred, const torch::Tensor& target,
                         const torch::Tensor& channel_w, Loss loss) {
  auto se = (pred - target).pow(2) * channel_w;
  return loss == Loss::sum ? se.sum() : se.mean();
}

}  // namespace tandem::train
