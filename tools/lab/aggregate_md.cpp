// sweep.md of tandem-lab aggregate: the tables docs/results.md is made of.
#include <array>
#include <cmath>

#include "tools/lab/aggregate.hpp"

namespace tandem::lab::agg {
namespace {

// The engineer's baselines (issue 11 item 5) plus constant velocity; poly8 is the paper's and
// is reported in its own rows, not as a candidate: it is never the best here.
constexpr std::array<const char*, 5> kBaselineRows = {"const_vel", "const_accel", "kalman_cv",
                                                      "kalman_ca", "poly_fit"};

// Per set, target and metric: the baseline with the lowest MSE (mean over the runs), and the
// network's and the runtime's per-run ratio to that baseline. The best is chosen per column, so
// the network meets the strongest opponent at every horizon.
void write_best_baseline(std::ostream& o, const Variant& v, const Options& opt) {
  const auto& sets = v.runs[0].sets;
  for (const char* pred : {"mlp_float", "runtime"}) {
    if (index_of(sets[0], pred) == sets[0].rows.size()) continue;
    o << "\n### " << v.name << ": " << pred << " / the best baseline per column ("
      << runs_text(v.runs.size()) << ")\n\nbaselines: const_vel, const_accel, kalman_cv, "
      << "kalman_ca, poly_fit (the best by mean MSE over the runs, named in each cell)\n\n"
      << "| set, target |";
    for (const Metric& m : opt.metrics) o << ' ' << m.key() << " |";
    o << "\n|---|";
    for (std::size_t m = 0; m < opt.metrics.size(); ++m) o << "---|";
    o << '\n';
    for (std::size_t s = 0; s < sets.size(); ++s) {
      for (const bool t : {false, true}) {
        if (t && sets[s].rows[0].mse_true.empty()) continue;
        const std::size_t p = index_of(sets[s], pred);
        if (p == sets[s].rows.size()) continue;
        o << "| " << sets[s].name << ", " << (t ? "true" : "filtered") << " |";
        for (const Metric& m : opt.metrics) {
          std::size_t best = sets[s].rows.size();
          double best_mse = INFINITY;
          for (const char* b : kBaselineRows) {
            const std::size_t q = index_of(sets[s], b);
            if (q == sets[s].rows.size()) continue;
            const double mse = cell(v, s, q, q, t, {m}).mse[0].mean;
            if (mse < best_mse) best_mse = mse, best = q;
          }
          if (best == sets[s].rows.size()) {
            o << " - |";
            continue;
          }
          o << ' ' << sets[s].rows[best].predictor << ": "
            << pm(cell(v, s, p, best, t, {m}).ratio[0]) << " |";
        }
        o << '\n';
      }
    }
  }
}

// The paper's flatness claim: least-squares slope of log MSE against log h over the summary
// metric's horizons (0: flat; constant velocity on smooth motion grows about as h^2), and the
// ratio of the last horizon's MSE to the first's. Filtered target, per run, then mean +- sd.
void write_flatness(std::ostream& o, const Variant& v, const Options& opt) {
  const Metric& mm = opt.metrics.back();
  const auto& sets = v.runs[0].sets;
  o << "\n### " << v.name << ": growth of the MSE over h" << mm.from_h << "-" << mm.to_h
    << " (filtered target, " << runs_text(v.runs.size()) << ")\n\nslope = d log MSE / d log h "
    << "(least squares), h" << mm.to_h << "/h" << mm.from_h << " = MSE(h" << mm.to_h << ") / MSE(h"
    << mm.from_h << ")\n\n| predictor |";
  for (const SetCurves& sc : sets)
    o << ' ' << sc.name << " slope | " << sc.name << " h" << mm.to_h << "/h" << mm.from_h << " |";
  o << "\n|---|";
  for (std::size_t k = 0; k < 2 * sets.size(); ++k) o << "---|";
  o << '\n';
  for (const char* pred : {"mlp_float", "runtime", "const_vel", "kalman_ca"}) {
    if (index_of(sets[0], pred) == sets[0].rows.size()) continue;
    o << "| " << pred << " |";
    for (std::size_t s = 0; s < sets.size(); ++s) {
      const std::size_t p = index_of(sets[s], pred);
      std::vector<double> slope, ratio;
      for (const Run& r : v.runs) {
        const Curve& c = r.sets[s].rows[p].mse;
        double sx = 0, sy = 0, sxx = 0, sxy = 0;
        const int n = mm.to_h - mm.from_h + 1;
        for (int h = mm.from_h; h <= mm.to_h; ++h) {
          const double x = std::log(static_cast<double>(h));
          const double y = std::log(c.at(static_cast<std::size_t>(h - 1)));
          sx += x, sy += y, sxx += x * x, sxy += x * y;
        }
        slope.push_back((n * sxy - sx * sy) / (n * sxx - sx * sx));
        ratio.push_back(c.at(static_cast<std::size_t>(mm.to_h - 1)) /
                        c.at(static_cast<std::size_t>(mm.from_h - 1)));
      }
      o << ' ' << pm(stat_of(std::move(slope))) << " | " << pm(stat_of(std::move(ratio))) << " |";
    }
    o << '\n';
  }
}

}  // namespace

void write_md(std::ostream& o, const std::vector<Variant>& vs, const Options& opt) {
  const std::size_t mean_m = opt.metrics.size() - 1;
  const std::string mkey = opt.metrics[mean_m].key();
  o << "# Seed sweep\n\n";
  if (!opt.note.empty()) o << opt.note << "\n\n";
  o << "mean +- sd over the runs (sample sd); ratio = MSE / " << opt.ratio_to
    << "'s MSE on the same windows of the same run (< 1: better), the " << mkey
    << " ratio is the ratio of the means; absolute MSE in (m/s)^2. Targets: filtered = the "
       "causal filter's velocity (what the robot measures), true = the motion's velocity.\n";
  for (const Variant& v : vs) {
    const auto& sets = v.runs[0].sets;
    const std::size_t n = v.runs.size();
    o << "\n## Variant " << v.name << " (" << runs_text(n) << ": ";
    for (std::size_t r = 0; r < n; ++r) o << (r ? ", " : "") << v.runs[r].label;
    o << ")\n\n### " << mkey << " / " << opt.ratio_to << ", mean +- sd (" << runs_text(n)
      << ")\n\n| predictor |";
    std::size_t cols = 0;
    for (const bool t : {false, true}) {
      for (std::size_t s = 0; s < sets.size(); ++s) {
        if (t && sets[s].rows[0].mse_true.empty()) continue;
        o << ' ' << sets[s].name << (t ? ", true" : "") << " |";
        ++cols;
      }
    }
    o << "\n|---|";
    for (std::size_t c = 0; c < cols; ++c) o << "---|";
    o << '\n';
    for (std::size_t p = 0; p < sets[0].rows.size(); ++p) {
      const std::string& pred = sets[0].rows[p].predictor;
      const bool is_ref = pred == opt.ratio_to;
      o << "| " << pred << (is_ref ? ", (m/s)^2" : "") << " |";
      for (const bool t : {false, true}) {
        for (std::size_t s = 0; s < sets.size(); ++s) {
          if (t && sets[s].rows[0].mse_true.empty()) continue;
          const std::size_t ps = index_of(sets[s], pred);
          if (ps == sets[s].rows.size()) {
            o << " - |";
            continue;
          }
          const Cell c = cell(v, s, ps, index_of(sets[s], opt.ratio_to), t, {opt.metrics[mean_m]});
          o << ' ' << pm(is_ref ? c.mse[0] : c.ratio[0]) << " (" << runs_text(n) << ") |";
        }
      }
      o << '\n';
    }
    for (std::size_t s = 0; s < sets.size(); ++s) {
      for (const bool t : {false, true}) {
        if (t && sets[s].rows[0].mse_true.empty()) continue;
        const std::size_t ref = index_of(sets[s], opt.ratio_to);
        for (const bool ratio : {true, false}) {
          o << "\n### " << sets[s].name << ", " << (t ? "true" : "filtered") << " target, "
            << (ratio ? "ratio to " + opt.ratio_to : std::string("MSE (m/s)^2")) << " ("
            << runs_text(n) << ")\n\n| predictor |";
          for (const Metric& m : opt.metrics) o << ' ' << m.key() << " |";
          o << "\n|---|";
          for (std::size_t m = 0; m < opt.metrics.size(); ++m) o << "---|";
          o << '\n';
          for (std::size_t p = 0; p < sets[s].rows.size(); ++p) {
            if (ratio && p == ref) continue;  // 1 by definition
            const Cell c = cell(v, s, p, ref, t, opt.metrics);
            o << "| " << sets[s].rows[p].predictor << " |";
            for (const Stat& st : ratio ? c.ratio : c.mse) o << ' ' << pm(st) << " |";
            o << '\n';
          }
        }
      }
    }
  }
  for (const Variant& v : vs) write_best_baseline(o, v, opt);
  for (const Variant& v : vs) write_flatness(o, v, opt);
  if (vs.size() < 2) return;
  // Variants side by side on the summary metric, for the sets and predictors they share.
  const auto& sets = vs[0].runs[0].sets;
  for (std::size_t s = 0; s < sets.size(); ++s) {
    o << "\n## Variants compared: " << sets[s].name << ", " << mkey << " / " << opt.ratio_to
      << " (filtered target)\n\n| predictor |";
    for (const Variant& v : vs) o << ' ' << v.name << " |";
    o << "\n|---|";
    for (std::size_t k = 0; k < vs.size(); ++k) o << "---|";
    o << '\n';
    for (const Row& row : sets[s].rows) {
      if (row.predictor == opt.ratio_to) continue;
      o << "| " << row.predictor << " |";
      for (const Variant& v : vs) {
        const auto& vsets = v.runs[0].sets;
        std::size_t vs_i = vsets.size();
        for (std::size_t k = 0; k < vsets.size(); ++k)
          if (vsets[k].name == sets[s].name) vs_i = k;
        bool found = false;
        if (vs_i < vsets.size()) {
          for (std::size_t p = 0; p < vsets[vs_i].rows.size(); ++p) {
            if (vsets[vs_i].rows[p].predictor != row.predictor) continue;
            const Cell c =
                cell(v, vs_i, p, index_of(vsets[vs_i], opt.ratio_to), false, {opt.metrics[mean_m]});
            o << ' ' << pm(c.ratio[0]) << " (" << runs_text(v.runs.size()) << ") |";
            found = true;
          }
        }
        if (!found) o << " - |";
      }
      o << '\n';
    }
  }
}

}  // namespace tandem::lab::agg
