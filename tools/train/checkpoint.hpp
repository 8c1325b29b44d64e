#pragma once
// Internal to tandem_train: everything a run needs to continue where it stopped — network,
// Adam moments, sampling RNG, counters, best weights so far, loss history.
#include <torch/torch.h>

#include <limits>
#include <string>
#include <vector>

#include "tools/train/net.hpp"
#include "tools/train/trainer.hpp"

namespace tandem::train {

struct CheckpointState {
  int stage = 0;               // engel: 0 = one-step, k = iterated stage; rollout: 0 or 1
  long stage_batches = 0;
  long total_batches = 0;
  int below = 0;               // consecutive validation batches under the threshold
  int stages_converged = 0;
  bool one_step_converged = false;
  double elapsed_s = 0.0;
  double best_metric = std::numeric_limits<double>::infinity();
  std::vector<LossPoint> history;
};

// Written to `path`.tmp and renamed, so a crash never leaves a half-written checkpoint.
bool save_checkpoint(const std::string& path, const TrainOptions& o, Net& net,
                     torch::optim::Adam& adam, at::Generator& gen, const CheckpointState& st,
                     const est::MlpWeights& best, std::string& error);
// Refuses a checkpoint of another method or activation (it would silently train a different
// thing), naming the field.
bool load_checkpoint(const std::string& path, const TrainOptions& o, Net& net,
                     torch::optim::Adam& adam, at::Generator& gen, CheckpointState& st,
                     est::MlpWeights& best, std::string& error);

}  // namespace tandem::train
