#pragma once
// Several training data sources with a weight each (e.g. the synthetic study next to a handful
// of real recordings): parsing of `--data DIR[:WEIGHT]`, the per-source dyad split (with
// held-out dyads and train-only sources), the weighted scaler, and the TrainData that the
// trainer samples from by source share. Torch-free, offline code.
#include <cstdint>
#include <string>
#include <vector>

#include "tools/data/dataset.hpp"
#include "tools/train/trainer.hpp"

namespace tandem::train {

struct SourceSpec {
  std::string dir;
  double weight = 1.0;             // relative share of sampled training windows, finite > 0
  bool train_only = false;         // every (non-excluded) dyad trains, none validates
  std::vector<int> exclude_dyads;  // neither trained nor validated (leave-one-out hold-out)
};

// "DIR" (weight 1) or "DIR:WEIGHT"; the last ':' splits, so a path with ':' needs ":WEIGHT".
// On error, the message names `option` and the value.
bool parse_source(const std::string& option, const std::string& value, SourceSpec& out,
                  std::string& error);
// "3" or "0,4,7": non-negative dyad ids.
bool parse_dyad_list(const std::string& option, const std::string& value, std::vector<int>& out,
                     std::string& error);

enum class ScalerFit : std::uint8_t {
  weighted,  // every training sample weighted by its source's share / the source's samples
  first,     // the first source's training dyads only (e.g. synthetic only)
};

struct SourceSplit {
  std::vector<std::size_t> train, val;   // indices into the source's Dataset::trials
  std::vector<int> train_dyads, val_dyads;
};

// The source's dyads minus its excluded ones, split by `split_seed` as data::split_by_dyad does
// (identical to it when nothing is excluded), or all to train when train_only. False with a
// message naming the source if an excluded dyad is not in it or nothing is left to train.
bool split_source(const data::Dataset& ds, const SourceSpec& spec, std::uint64_t split_seed,
                  double train_fraction, SourceSplit& out, std::string& error);

// Appends the source's split trials to `td` as source `index` (train_source / val_source), with
// its noisy copy when noise_mm > 0 (seeded by seed, index and trial, so runs repeat; source 0
// draws exactly the single-source trainer's noise).
void add_source(const data::Dataset& ds, const SourceSplit& split, int index, double noise_mm,
                std::uint64_t seed, TrainData& td);

// Shares = weights / their sum, into td.source_share (one entry per source).
void set_shares(const std::vector<SourceSpec>& specs, TrainData& td);

// Per-channel mean / std over td.train, weighted as `fit` says (needs train_source set).
est::Scaler fit_weighted_scaler(const TrainData& td, ScalerFit fit);

// One line that identifies the data set-up (dirs, weights, exclusions, train-only, split seed,
// scaler): recorded in checkpoints, so a resume with other data is refused.
std::string describe_sources(const std::vector<SourceSpec>& specs, std::uint64_t split_seed,
                             ScalerFit fit);

}  // namespace tandem::train
