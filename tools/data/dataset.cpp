#include "tools/data/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "hal/sim/rng.hpp"
#include "tools/data/csv.hpp"

namespace tandem::data {
namespace {

// Valid rows of a trial after dropping repeated (frozen) frames: runs of exact repeats up to
// max_gap_s are missing data; longer runs are kept, since a tracker that freezes that long
// normally drops out instead, and quantised data of a resting table does repeat.
std::vector<std::size_t> valid_rows(const TrialCsv& raw, double max_gap_s) {
  std::vector<std::size_t> keep;
  const std::size_t n = raw.t_s.size();
  std::size_t i = 0;
  while (i < n) {
    std::size_t j = i + 1;
    while (j < n && raw.position_m[j] == raw.position_m[i]) ++j;
    // rows i+1 .. j-1 repeat row i
    const bool real_rest = j - 1 > i && raw.t_s[j - 1] - raw.t_s[i] > max_gap_s;
    for (std::size_t r = i; r < (real_rest ? j : i + 1); ++r) keep.push_back(r);
    i = j;
  }
  return keep;
}

Vec3 hermite(const Vec3& p0, const Vec3& m0, const Vec3& p1, const Vec3& m1, double h, double u) {
  const double u2 = u * u, u3 = u2 * u;
  const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2,
               h11 = u3 - u2;
  Vec3 out{};
  for (std::size_t k = 0; k < 3; ++k) out[k] = h00 * p0[k] + h10 * h * m0[k] + h01 * p1[k] + h11 * h * m1[k];
  return out;
}

// Catmull-Rom style slope at valid row idx[k] from its valid neighbours.
Vec3 slope(const TrialCsv& raw, const std::vector<Vec3>& values,
           const std::vector<std::size_t>& idx, std::size_t lo, std::size_t hi, std::size_t k) {
  const std::size_t a = idx[k > lo ? k - 1 : k], b = idx[k + 1 < hi ? k + 1 : k];
  Vec3 m{};
  const double dt = raw.t_s[b] - raw.t_s[a];
  if (dt <= 0) return m;
  for (std::size_t c = 0; c < 3; ++c) m[c] = (values[b][c] - values[a][c]) / dt;
  return m;
}

// One run of valid rows with no gap longer than max_gap_s, resampled onto the grid: the
// positions, or (values = the true velocities) any other per-row quantity the same way.
std::vector<Vec3> resample(const TrialCsv& raw, const std::vector<Vec3>& values,
                           const std::vector<std::size_t>& idx, std::size_t lo, std::size_t hi,
                           double dt, std::size_t& repaired) {
  std::vector<Vec3> out;
  const double t0 = raw.t_s[idx[lo]], t_end = raw.t_s[idx[hi - 1]];
  const double tol = 1e-3 * dt;
  std::size_t k = lo;
  for (std::size_t g = 0;; ++g) {
    const double t = t0 + static_cast<double>(g) * dt;
    if (t > t_end + tol) break;
    while (k + 1 < hi && raw.t_s[idx[k + 1]] <= t + tol) ++k;
    const std::size_t r = idx[k];
    if (std::abs(raw.t_s[r] - t) <= tol || k + 1 >= hi) {
      out.push_back(values[r]);
      continue;
    }
    const std::size_t r1 = idx[k + 1];
    const double h = raw.t_s[r1] - raw.t_s[r];
    if (h > 1.5 * dt) ++repaired;
    out.push_back(hermite(values[r], slope(raw, values, idx, lo, hi, k), values[r1],
                          slope(raw, values, idx, lo, hi, k + 1), h, (t - raw.t_s[r]) / h));
  }
  return out;
}

std::string join(const std::string& dir, const std::string& file) {
  std::string p = dir;
  if (!p.empty() && p.back() != '/') p += '/';
  p += file;
  return p;
}

}  // namespace

std::size_t Dataset::total_samples() const {
  std::size_t n = 0;
  for (const auto& t : trials) n += t.samples.size();
  return n;
}

std::vector<est::Sample> filter_positions(const std::vector<Vec3>& positions_m,
                                          const est::CausalFilterConfig& filter) {
  est::CausalFilter3 f(filter);
  std::vector<est::Sample> out;
  out.reserve(positions_m.size());
  for (const Vec3& p : positions_m) {
    f.push(p);
    out.push_back(f.sample());
  }
  return out;
}

std::vector<Vec3> zero_phase_velocity(const std::vector<Vec3>& positions_m, double cutoff_hz,
                                      double dt_s) {
  const std::size_t n = positions_m.size();
  std::vector<Vec3> out(n, Vec3{});
  if (n < 2) return out;
  // 1 s of reflection each side: the 8 Hz Butterworth's impulse response has died out by then.
  const std::size_t pad =
      std::min<std::size_t>(n - 1, static_cast<std::size_t>(std::lround(1.0 / dt_s)));
  std::vector<double> x(n + 2 * pad);
  for (std::size_t c = 0; c < 3; ++c) {
    const double first = positions_m[0][c], last = positions_m[n - 1][c];
    for (std::size_t i = 0; i < pad; ++i) {
      x[i] = 2 * first - positions_m[pad - i][c];
      x[pad + n + i] = 2 * last - positions_m[n - 2 - i][c];
    }
    for (std::size_t k = 0; k < n; ++k) x[pad + k] = positions_m[k][c];
    est::Biquad forward(cutoff_hz, dt_s), backward(cutoff_hz, dt_s);
    forward.settle(x.front());
    for (double& v : x) v = forward.step(v);
    backward.settle(x.back());
    for (auto it = x.rbegin(); it != x.rend(); ++it) *it = backward.step(*it);
    for (std::size_t k = 0; k < n; ++k) out[k][c] = (x[pad + k + 1] - x[pad + k - 1]) / (2 * dt_s);
  }
  return out;
}

std::vector<est::Sample> noisy_samples(const TrialSamples& trial, double noise_m,
                                       std::uint64_t seed, const est::CausalFilterConfig& filter) {
  sim::Rng rng(seed);
  std::vector<Vec3> pos = trial.lead_in_m;
  pos.insert(pos.end(), trial.positions_m.begin(), trial.positions_m.end());
  for (Vec3& p : pos) {
    for (double& v : p) v += noise_m * rng.normal();
  }
  std::vector<est::Sample> out = filter_positions(pos, filter);
  out.erase(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(trial.lead_in_m.size()));
  return out;
}

std::vector<GridSegment> grid_segments(const TrialCsv& raw, double dt_s, double max_gap_s) {
  std::vector<GridSegment> out;
  if (raw.t_s.size() < 2) return out;
  const std::vector<std::size_t> idx = valid_rows(raw, max_gap_s);
  std::size_t lo = 0;
  while (lo < idx.size()) {
    std::size_t hi = lo + 1;
    while (hi < idx.size() && raw.t_s[idx[hi]] - raw.t_s[idx[hi - 1]] <= max_gap_s + 0.5 * dt_s) ++hi;
    GridSegment g;
    g.t0_s = raw.t_s[idx[lo]];
    g.positions_m = resample(raw, raw.position_m, idx, lo, hi, dt_s, g.repaired);
    if (!raw.velocity_true_mps.empty()) {
      std::size_t unused = 0;
      g.velocity_true_mps = resample(raw, raw.velocity_true_mps, idx, lo, hi, dt_s, unused);
    }
    out.push_back(std::move(g));
    lo = hi;
  }
  return out;
}

// Repairs and filters one trial; appends its usable segments to `out`.
static void preprocess(const TrialCsv& raw, const ManifestRow& row, const PreprocessOptions& opt,
                       Dataset& out) {
  if (raw.t_s.size() < 2) {
    ++out.dropped_short;
    return;
  }
  const est::CausalFilter3 probe(opt.filter);
  const auto warmup = static_cast<std::size_t>(probe.warmup_samples());
  int segment = 0;
  for (GridSegment& g : grid_segments(raw, opt.filter.sample_period_s, opt.max_gap_s)) {
    std::vector<Vec3>& pos = g.positions_m;
    std::vector<est::Sample> samples = filter_positions(pos, opt.filter);
    if (pos.size() < warmup + static_cast<std::size_t>(opt.min_samples)) {
      ++out.dropped_short;
      continue;
    }
    const auto skip = static_cast<std::ptrdiff_t>(warmup);
    TrialSamples t;
    t.file = row.file;
    t.dyad = row.dyad;
    t.task = row.task;
    t.rep = row.rep;
    t.follower = row.follower;
    t.segment = segment++;
    t.test = row.test;
    t.lead_in_m.assign(pos.begin(), pos.begin() + skip);
    t.positions_m.assign(pos.begin() + skip, pos.end());
    t.samples.assign(samples.begin() + skip, samples.end());
    t.t0_s = g.t0_s + static_cast<double>(skip) * opt.filter.sample_period_s;
    if (!g.velocity_true_mps.empty()) {
      t.velocity_true_mps.assign(g.velocity_true_mps.begin() + skip, g.velocity_true_mps.end());
      t.velocity_true_exact = true;
    } else {
      // Over the whole segment, lead-in included, so the reflected start is outside the trial.
      const std::vector<Vec3> v =
          zero_phase_velocity(pos, opt.filter.position_cutoff_hz, opt.filter.sample_period_s);
      t.velocity_true_mps.assign(v.begin() + skip, v.end());
    }
    out.repaired_frames += g.repaired;
    out.trials.push_back(std::move(t));
  }
}

Dataset load_dataset(const std::string& dir, const PreprocessOptions& options) {
  if (const char* e = est::validate(options.filter)) {
    std::ostringstream m;
    m << "preprocess options: filter." << e;
    throw DataError(m.str());
  }
  Dataset ds;
  ds.dir = dir;
  const std::vector<ManifestRow> rows = read_manifest(join(dir, "manifest.csv"));
  for (const ManifestRow& row : rows) {
    if (row.bad) {
      ++ds.dropped_bad;
      continue;
    }
    if (row.test && !options.include_test) {
      ++ds.held_out_test;
      continue;
    }
    preprocess(read_trial_csv(join(dir, row.file)), row, options, ds);
  }
  if (ds.trials.empty()) {
    std::ostringstream m;
    m << dir << "/manifest.csv: no usable trial, expected at least one good trial of "
      << options.min_samples << "+ samples";
    throw DataError(m.str());
  }
  return ds;
}

Split split_by_dyad(const Dataset& dataset, std::uint64_t seed, double train_fraction) {
  return split_by_dyad_excluding(dataset, seed, train_fraction, {});
}

Split split_by_dyad_excluding(const Dataset& dataset, std::uint64_t seed, double train_fraction,
                              const std::vector<int>& excluded) {
  std::set<int> unique, test;
  for (const auto& t : dataset.trials) (t.test ? test : unique).insert(t.dyad);
  for (int d : test) {
    if (unique.count(d) != 0) {
      std::ostringstream m;
      m << dataset.dir << "/manifest.csv: dyad " << d
        << " has test and dev trials, expected each dyad's trials all in one split";
      throw DataError(m.str());
    }
  }
  for (int d : excluded) unique.erase(d);
  std::vector<int> dyads(unique.begin(), unique.end());
  sim::Rng rng(sim::Rng::mix(seed, 0x5B11'7000ULL));
  for (std::size_t i = dyads.size(); i > 1; --i) {
    const auto j = static_cast<std::size_t>(rng.uniform_int(0, static_cast<int>(i) - 1));
    std::swap(dyads[i - 1], dyads[j]);
  }
  const int n = static_cast<int>(dyads.size());
  int n_train = static_cast<int>(std::lround(train_fraction * n));
  if (n >= 2) n_train = std::clamp(n_train, 1, n - 1);
  Split s;
  s.train_dyads.assign(dyads.begin(), dyads.begin() + n_train);
  s.val_dyads.assign(dyads.begin() + n_train, dyads.end());
  s.test_dyads.assign(test.begin(), test.end());
  std::sort(s.train_dyads.begin(), s.train_dyads.end());
  std::sort(s.val_dyads.begin(), s.val_dyads.end());
  for (std::size_t i = 0; i < dataset.trials.size(); ++i) {
    if (dataset.trials[i].test) {
      s.test.push_back(i);
      continue;
    }
    const int d = dataset.trials[i].dyad;
    if (std::binary_search(s.train_dyads.begin(), s.train_dyads.end(), d)) {
      s.train.push_back(i);
    } else if (std::binary_search(s.val_dyads.begin(), s.val_dyads.end(), d)) {
      s.val.push_back(i);
    }
  }
  return s;
}

est::Scaler fit_scaler(const Dataset& dataset, const std::vector<std::size_t>& trials) {
  std::array<double, est::kChannels> sum{}, sq{};
  double n = 0;
  for (std::size_t i : trials) {
    for (const est::Sample& s : dataset.trials.at(i).samples) {
      for (std::size_t c = 0; c < s.size(); ++c) {
        const double v = s[c];
        sum[c] += v;
        sq[c] += v * v;
      }
      n += 1;
    }
  }
  est::Scaler sc;
  for (std::size_t c = 0; c < sum.size(); ++c) {
    const double mean = n > 0 ? sum[c] / n : 0.0;
    const double var = n > 0 ? std::max(0.0, sq[c] / n - mean * mean) : 0.0;
    const double sd = std::sqrt(var);
    sc.mean[c] = static_cast<float>(mean);
    sc.std[c] = sd > 1e-9 ? static_cast<float>(sd) : 1.0f;
  }
  return sc;
}

std::vector<WindowRef> index_windows(const Dataset& dataset, const std::vector<std::size_t>& trials,
                                     int horizon, int stride) {
  std::vector<WindowRef> out;
  const auto need = static_cast<std::size_t>(est::kWindow + std::max(horizon, 0));
  const auto step = static_cast<std::size_t>(std::max(stride, 1));
  for (std::size_t i : trials) {
    const std::size_t n = dataset.trials.at(i).samples.size();
    for (std::size_t s = 0; s + need <= n; s += step) out.push_back({i, s});
  }
  return out;
}

std::vector<std::vector<est::Sample>> sample_series(const Dataset& dataset,
                                                    const std::vector<std::size_t>& trials) {
  std::vector<std::vector<est::Sample>> out;
  out.reserve(trials.size());
  for (std::size_t i : trials) out.push_back(dataset.trials.at(i).samples);
  return out;
}

}  // namespace tandem::data
