#pragma once
// tandem-lab aggregate's data (tools/lab/cmd_aggregate.cpp reads the runs and writes sweep.json;
// aggregate_md.cpp writes sweep.md): per variant, the runs' per-horizon MSE curves of every
// set and predictor, and the statistics over the runs.
#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

namespace tandem::lab::agg {

using Curve = std::vector<double>;
struct Row {
  std::string predictor;
  Curve mse, mse_true;  // mse_true empty when the eval had no true targets
};
struct SetCurves {
  std::string name;
  std::vector<Row> rows;
};
struct Run {
  std::string label, file;
  std::vector<SetCurves> sets;
};
struct Variant {
  std::string name;
  std::vector<Run> runs;
};

// A metric: one horizon (from == to) or the mean over from..to.
struct Metric {
  int from_h = 1, to_h = 1;
  // snprintf, not string operator+: GCC 12 reports a false -Wrestrict on the chained form.
  std::string key() const {
    char b[32];
    if (from_h == to_h)
      std::snprintf(b, sizeof b, "h%d", from_h);
    else
      std::snprintf(b, sizeof b, "h%d-%d", from_h, to_h);
    return b;
  }
  double of(const Curve& c) const {
    double s = 0;
    for (int h = from_h; h <= to_h; ++h) s += c.at(static_cast<std::size_t>(h - 1));
    return s / (to_h - from_h + 1);
  }
};

struct Stat {
  double mean = 0, sd = NAN;  // sd: sample standard deviation; NaN for one value
  std::vector<double> values;
};
Stat stat_of(std::vector<double> v);

// One predictor of one set, one target: per metric, absolute MSE and ratio to the reference.
struct Cell {
  std::vector<Stat> mse, ratio;  // indexed like the metrics
};
Cell cell(const Variant& v, std::size_t set, std::size_t pred, std::size_t ref, bool use_true,
          const std::vector<Metric>& metrics);

struct Options {
  std::string out, ratio_to = "const_vel", note;
  std::vector<Metric> metrics;
};

std::string pm(const Stat& s);  // "mean +- sd" in docs/results.md's style
std::string runs_text(std::size_t n);
std::size_t index_of(const SetCurves& s, const std::string& pred);  // rows.size(): absent

// The last metric is the summary one (the mean over horizons).
void write_md(std::ostream& o, const std::vector<Variant>& vs, const Options& opt);

}  // namespace tandem::lab::agg
