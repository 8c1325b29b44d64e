#include "tools/train/sources.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>

#include "hal/sim/rng.hpp"

namespace tandem::train {

bool parse_source(const std::string& option, const std::string& value, SourceSpec& out,
                  std::string& error) {
  out = SourceSpec{};
  const std::size_t colon = value.rfind(':');
  out.dir = colon == std::string::npos ? value : value.substr(0, colon);
  if (colon != std::string::npos) {
    const std::string w = value.substr(colon + 1);
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(w.c_str(), &end);
    if (w.empty() || end != w.c_str() + w.size() || errno != 0 || !std::isfinite(x) || !(x > 0.0)) {
      error = option + " '" + value + "': the weight after the last ':' must be a finite number "
              "> 0, got '" + w + "' (syntax DIR or DIR:WEIGHT)";
      return false;
    }
    out.weight = x;
  }
  if (out.dir.empty()) {
    error = option + " '" + value + "': no directory before ':' (syntax DIR or DIR:WEIGHT)";
    return false;
  }
  return true;
}

bool parse_dyad_list(const std::string& option, const std::string& value, std::vector<int>& out,
                     std::string& error) {
  out.clear();
  std::size_t pos = 0;
  while (pos <= value.size()) {
    const std::size_t comma = std::min(value.find(',', pos), value.size());
    const std::string item = value.substr(pos, comma - pos);
    char* end = nullptr;
    const long d = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || end != item.c_str() + item.size() || d < 0 || d > 1000000) {
      error = option + " '" + value + "': expected dyad ids >= 0 separated by ',', got '" + item +
              "'";
      return false;
    }
    out.push_back(static_cast<int>(d));
    pos = comma + 1;
  }
  return true;
}

bool split_source(const data::Dataset& ds, const SourceSpec& spec, std::uint64_t split_seed,
                  double train_fraction, SourceSplit& out, std::string& error) {
  std::set<int> dyads;
  for (const auto& t : ds.trials) dyads.insert(t.dyad);
  for (int d : spec.exclude_dyads) {
    if (dyads.count(d) == 0) {
      error = spec.dir + ": --exclude-dyads " + std::to_string(d) + " is not a dyad of this source (" +
              std::to_string(dyads.size()) + " dyads" +
              (dyads.empty() ? std::string()
                             : ", " + std::to_string(*dyads.begin()) + ".." +
                                   std::to_string(*dyads.rbegin())) +
              ")";
      return false;
    }
  }
  const data::Split s = data::split_by_dyad_excluding(ds, split_seed, spec.train_only ? 1.0 : train_fraction,
                                                      spec.exclude_dyads);
  out = SourceSplit{};
  out.train = s.train;
  out.val = s.val;
  out.train_dyads = s.train_dyads;
  out.val_dyads = s.val_dyads;
  if (spec.train_only) {
    // split_by_dyad keeps one dyad for validation whenever there are two; train-only wants none.
    out.train.insert(out.train.end(), out.val.begin(), out.val.end());
    std::sort(out.train.begin(), out.train.end());
    out.train_dyads.insert(out.train_dyads.end(), out.val_dyads.begin(), out.val_dyads.end());
    std::sort(out.train_dyads.begin(), out.train_dyads.end());
    out.val.clear();
    out.val_dyads.clear();
  }
  if (out.train.empty()) {
    error = spec.dir + ": no training trials left (" + std::to_string(dyads.size()) + " dyads, " +
            std::to_string(spec.exclude_dyads.size()) + " excluded)";
    return false;
  }
  return true;
}

void add_source(const data::Dataset& ds, const SourceSplit& split, int index, double noise_mm,
                std::uint64_t seed, TrainData& td) {
  // Source 0 keeps the single-source trainer's noise seeds (its shipped model reproduces).
  const std::uint64_t noise_seed =
      index == 0 ? seed ^ 0x401'5E00ULL
                 : sim::Rng::mix(seed ^ 0x401'5E00ULL, 0x5045'0000ULL + static_cast<std::uint64_t>(index));
  for (std::size_t i : split.train) {
    td.train.push_back(ds.trials[i].samples);
    td.train_source.push_back(index);
    if (noise_mm > 0.0) {
      td.train_noisy.push_back(data::noisy_samples(ds.trials[i], 1e-3 * noise_mm, sim::Rng::mix(noise_seed, i)));
    }
  }
  for (std::size_t i : split.val) {
    td.val.push_back(ds.trials[i].samples);
    td.val_source.push_back(index);
  }
}

void set_shares(const std::vector<SourceSpec>& specs, TrainData& td) {
  double sum = 0.0;
  for (const auto& s : specs) sum += s.weight;
  td.source_share.clear();
  for (const auto& s : specs) td.source_share.push_back(s.weight / sum);
}

est::Scaler fit_weighted_scaler(const TrainData& td, ScalerFit fit) {
  const std::size_t n_src = td.source_share.size();
  std::vector<double> samples(n_src, 0.0);
  for (std::size_t i = 0; i < td.train.size(); ++i) {
    samples[static_cast<std::size_t>(td.train_source[i])] += static_cast<double>(td.train[i].size());
  }
  std::array<double, est::kChannels> sum{}, sq{};
  double wsum = 0.0;
  for (std::size_t i = 0; i < td.train.size(); ++i) {
    const auto src = static_cast<std::size_t>(td.train_source[i]);
    if (fit == ScalerFit::first && src != 0) continue;
    // Unit weights with one source: the same sums, bit for bit, as data::fit_scaler.
    const double w = fit == ScalerFit::first || n_src == 1 ? 1.0 : td.source_share[src] / samples[src];
    for (const est::Sample& s : td.train[i]) {
      for (std::size_t c = 0; c < s.size(); ++c) {
        const double v = s[c];
        sum[c] += w * v;
        sq[c] += w * v * v;
      }
      wsum += w;
    }
  }
  est::Scaler sc;
  for (std::size_t c = 0; c < sum.size(); ++c) {
    const double mean = wsum > 0 ? sum[c] / wsum : 0.0;
    const double sd = wsum > 0 ? std::sqrt(std::max(0.0, sq[c] / wsum - mean * mean)) : 0.0;
    sc.mean[c] = static_cast<float>(mean);
    sc.std[c] = sd > 1e-9 ? static_cast<float>(sd) : 1.0f;  // as data::fit_scaler
  }
  return sc;
}

std::string describe_sources(const std::vector<SourceSpec>& specs, std::uint64_t split_seed,
                             ScalerFit fit) {
  std::ostringstream o;
  o.precision(17);
  o << "split-seed=" << split_seed << " scaler=" << (fit == ScalerFit::first ? "first" : "weighted");
  for (const auto& s : specs) {
    o << " | " << s.dir << " weight=" << s.weight << (s.train_only ? " train-only" : "");
    if (!s.exclude_dyads.empty()) {
      o << " exclude=";
      for (std::size_t i = 0; i < s.exclude_dyads.size(); ++i) o << (i ? "," : "") << s.exclude_dyads[i];
    }
  }
  return o.str();
}

}  // namespace tandem::train
