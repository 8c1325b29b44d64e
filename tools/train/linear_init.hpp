#pragma once
// Internal to tandem_train: the ridge least-squares one-step linear predictor on z-scored
// windows, next = newest + W x + b, fitted in closed form (Eigen, double). It is the `linear`
// starting point of the MLP (init_carriers embeds it in 12 carrier units): iterated 50 times it
// already beats constant velocity clearly on the dyad data, and a network that starts there
// only has to learn what a linear map cannot, instead of re-discovering the linear part from
// noise in a few thousand batches.
#include <array>
#include <string>
#include <vector>

#include "tools/train/trainer.hpp"

namespace tandem::train {

struct LinearOneStep {
  std::vector<float> w;              // [kChannels][kInputs] row-major, z units: the full map
  std::array<float, est::kChannels> b{};  // (the identity on the newest sample is folded in)
};

// Fits on every `stride`-th training window. When `noisy` is not empty (same trials, same
// lengths), every window is used twice: once with measured inputs and once with the noisy ones,
// targets always measured. `ridge` is relative to the mean diagonal of the normal matrix.
// `trial_weight`, when not empty, weights every window of trial i by trial_weight[i] (weighted
// least squares: several sources at their shares, see row_weights_by_share).
bool fit_linear_one_step(const std::vector<Series>& train, const std::vector<Series>& noisy,
                         const est::Scaler& scaler, int stride, double ridge, LinearOneStep& out,
                         std::string& error, const std::vector<double>& trial_weight = {});

// Per-trial window weights so that source s's windows (every `stride`-th) together weigh
// share[s] of the fit, normalised to a mean weight of 1 per window.
std::vector<double> row_weights_by_share(const std::vector<Series>& train,
                                         const std::vector<int>& trial_source,
                                         const std::vector<double>& share, int stride);

}  // namespace tandem::train
