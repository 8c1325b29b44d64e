// tandem-lab aggregate: mean and standard deviation over the runs of a seed sweep
// (tools/sweep.sh), per variant, set, predictor, target and horizon, from the runs' eval
// results.json: OUT/sweep.json (every statistic with the per-run values it came from) and
// OUT/sweep.md (tables to paste into docs/results.md).
// results.json is read, not the mse_<set>.csv files: it carries 9 significant digits (the
// CSVs 6) and both targets in one file. It is JSON, which yaml-cpp parses (JSON is YAML 1.2
// flow style) and which tandem-lab already links through the firmware's config loader.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tools/lab/aggregate.hpp"
#include "tools/lab/lab.hpp"

namespace tandem::lab {
using namespace agg;
namespace agg {
namespace {

constexpr const char* kUsage =
    "usage: tandem-lab aggregate --out DIR [--horizons 1,10,25,50,100] [--mean-h 1-50]\n"
    "                            [--ratio-to const_vel] [--note TEXT] VARIANT/RUN=RESULTS ...\n"
    "  VARIANT/RUN=RESULTS  one run: its variant (e.g. shipped), its name (e.g. split1_seed2)\n"
    "                       and its `tandem-lab eval` results.json; every run of a variant must\n"
    "                       hold the same sets and predictors\n"
    "  --horizons LIST      horizons (steps of 5 ms) reported on their own\n"
    "  --mean-h A-B         also the mean MSE over horizons A..B; its ratio is the ratio of the\n"
    "                       means (docs/results.md's metric)\n"
    "  --ratio-to NAME      the predictor every ratio divides by, per run, set, target, horizon\n"
    "  --note TEXT          a line under sweep.md's title (the sweep's settings)\n"
    "  writes DIR/sweep.json {variants: {V: {runs, sets: {S: {P: {filtered|true: {mse|ratio:\n"
    "  {h1.., h1-50: {mean, sd, n, values}}}}}}}}} (sd: sample standard deviation, n - 1; null\n"
    "  for one run) and DIR/sweep.md\n";

struct AggregateError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

Curve read_curve(const YAML::Node& n, const std::string& where) {
  if (!n.IsSequence() || n.size() == 0)
    throw AggregateError(where + ": expected a non-empty array of MSE values");
  Curve c;
  for (const auto& v : n) {
    try {
      c.push_back(v.as<double>());
    } catch (const YAML::Exception&) {
      throw AggregateError(where + ": '" + v.Scalar() + "' is not a number");
    }
  }
  return c;
}

// The sets of results.json are the keys whose values map predictors to {"mse": [...]};
// "true_target" and "baseline_fit" are descriptions, not sets.
Run read_run(const std::string& label, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw AggregateError(file + ": cannot read, expected a `tandem-lab eval` results.json");
  } catch (const YAML::Exception& e) {
    throw AggregateError(file + ": not JSON (" + e.what() +
                         "), expected a `tandem-lab eval` results.json");
  }
  if (!root.IsMap()) throw AggregateError(file + ": expected a JSON object of sets");
  Run run{label, file, {}};
  for (const auto& set : root) {
    const std::string name = set.first.as<std::string>();
    if (name == "true_target" || name == "baseline_fit") continue;
    if (!set.second.IsMap()) throw AggregateError(file + ": set '" + name + "' is not an object");
    SetCurves sc{name, {}};
    for (const auto& p : set.second) {
      const std::string pred = p.first.as<std::string>();
      const std::string where = file + ": " + name + "." + pred;
      if (!p.second.IsMap() || !p.second["mse"])
        throw AggregateError(where + ": expected an object with \"mse\"");
      Row r{pred, read_curve(p.second["mse"], where + ".mse"), {}};
      if (p.second["mse_true"]) r.mse_true = read_curve(p.second["mse_true"], where + ".mse_true");
      sc.rows.push_back(std::move(r));
    }
    run.sets.push_back(std::move(sc));
  }
  if (run.sets.empty()) throw AggregateError(file + ": no set, expected e.g. \"test\": {...}");
  return run;
}

// Every run is compared with the variant's first: mixing evals of different --sets or with
// and without a runtime row would silently average different things.
void check_same_layout(const Variant& v, const std::string& ratio_to, int need_h) {
  const Run& first = v.runs.front();
  for (const Run& r : v.runs) {
    const auto differs = [&](const std::string& what) {
      return AggregateError(r.file + ": " + what + ", expected the layout of " + first.file +
                            " (same `tandem-lab eval --sets` and runtime row in every run of " +
                            "variant '" + v.name + "')");
    };
    if (r.sets.size() != first.sets.size()) throw differs("a different number of sets");
    for (std::size_t s = 0; s < r.sets.size(); ++s) {
      const SetCurves& a = r.sets[s];
      const SetCurves& b = first.sets[s];
      if (a.name != b.name) throw differs("set '" + a.name + "' where '" + b.name + "' was");
      if (a.rows.size() != b.rows.size()) throw differs("set " + a.name + ": other predictors");
      bool has_ref = false;
      for (std::size_t p = 0; p < a.rows.size(); ++p) {
        const Row& x = a.rows[p];
        if (x.predictor != b.rows[p].predictor)
          throw differs("set " + a.name + ": predictor '" + x.predictor + "' where '" +
                        b.rows[p].predictor + "' was");
        if (x.mse_true.empty() != b.rows[p].mse_true.empty())
          throw differs("set " + a.name + "." + x.predictor + ": mse_true present in one only");
        if (static_cast<int>(x.mse.size()) < need_h ||
            (!x.mse_true.empty() && static_cast<int>(x.mse_true.size()) < need_h))
          throw AggregateError(r.file + ": " + a.name + "." + x.predictor + " has " +
                               std::to_string(x.mse.size()) + " horizons, expected at least " +
                               std::to_string(need_h));
        has_ref = has_ref || x.predictor == ratio_to;
      }
      if (!has_ref)
        throw AggregateError(r.file + ": set " + a.name + " has no predictor '" + ratio_to +
                             "', expected it for --ratio-to");
    }
  }
}

}  // namespace

Stat stat_of(std::vector<double> v) {
  Stat s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  // Identical values (a baseline on the fixed test dyads) have sd 0 and their own value as
  // mean, not the last-bit residue of summing them.
  if (std::all_of(v.begin(), v.end(), [&](double x) { return x == v.front(); })) {
    s.mean = v.front();
    if (v.size() > 1) s.sd = 0;
  } else if (v.size() > 1) {
    double ss = 0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(ss / static_cast<double>(v.size() - 1));
  }
  s.values = std::move(v);
  return s;
}

Cell cell(const Variant& v, std::size_t set, std::size_t pred, std::size_t ref, bool use_true,
          const std::vector<Metric>& metrics) {
  Cell c;
  for (const Metric& m : metrics) {
    std::vector<double> abs, rat;
    for (const Run& r : v.runs) {
      const Row& p = r.sets[set].rows[pred];
      const Row& q = r.sets[set].rows[ref];
      const double a = m.of(use_true ? p.mse_true : p.mse);
      abs.push_back(a);
      rat.push_back(a / m.of(use_true ? q.mse_true : q.mse));
    }
    c.mse.push_back(stat_of(std::move(abs)));
    c.ratio.push_back(stat_of(std::move(rat)));
  }
  return c;
}

namespace {
std::string num(double v) {
  if (std::isnan(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", std::isfinite(v) ? v : 1e300);  // JSON has no Infinity
  return b;
}
}  // namespace

namespace {
// Means in the style of docs/results.md: 3 decimals near 1 (ratios), else 3 significant
// digits kept (0.0200, not 0.02); spreads with 2 significant digits.
std::string short_num(double v) {
  char b[32];
  const double a = std::fabs(v);
  if (a >= 0.1 && a < 10) {
    std::snprintf(b, sizeof b, "%.3f", v);
    return b;
  }
  std::snprintf(b, sizeof b, "%#.3g", v);
  std::string s = b;
  if (!s.empty() && s.back() == '.') s.pop_back();  // "%#g" keeps the point of "123."
  return s;
}
}  // namespace
// Spreads of 10 and more are rounded to 2 significant digits without an exponent (130, not
// 1.3e+02): they sit next to means printed that way.
std::string pm(const Stat& s) {
  if (std::isnan(s.sd)) return short_num(s.mean);
  char b[32];
  if (s.sd >= 10 && s.sd < 1e6) {
    const double unit = std::pow(10.0, std::floor(std::log10(s.sd)) - 1);
    std::snprintf(b, sizeof b, "%.0f", std::round(s.sd / unit) * unit);
  } else {
    std::snprintf(b, sizeof b, "%.2g", s.sd);
  }
  return short_num(s.mean) + " +- " + b;
}
std::string runs_text(std::size_t n) {
  return std::to_string(n) + (n == 1 ? " run" : " runs");
}

namespace {
const Row& row0(const Variant& v, std::size_t s, std::size_t p) {
  return v.runs[0].sets[s].rows[p];
}
}  // namespace
std::size_t index_of(const SetCurves& s, const std::string& pred) {
  for (std::size_t p = 0; p < s.rows.size(); ++p)
    if (s.rows[p].predictor == pred) return p;
  return s.rows.size();
}

}  // namespace agg

namespace {

void write_json(std::ostream& o, const std::vector<Variant>& vs, const Options& opt) {
  o << "{\n \"ratio_to\": \"" << opt.ratio_to << "\",\n \"metrics\": [";
  for (std::size_t m = 0; m < opt.metrics.size(); ++m)
    o << (m ? ", " : "") << '"' << opt.metrics[m].key() << '"';
  o << "],\n \"variants\": {";
  for (std::size_t vi = 0; vi < vs.size(); ++vi) {
    const Variant& v = vs[vi];
    o << (vi ? ",\n  " : "\n  ") << '"' << v.name << "\": {\n   \"runs\": [";
    for (std::size_t r = 0; r < v.runs.size(); ++r)
      o << (r ? ", " : "") << "{\"name\": \"" << v.runs[r].label << "\", \"results\": \""
        << v.runs[r].file << "\"}";
    o << "],\n   \"sets\": {";
    const auto& sets = v.runs[0].sets;
    for (std::size_t s = 0; s < sets.size(); ++s) {
      o << (s ? ",\n    " : "\n    ") << '"' << sets[s].name << "\": {";
      const std::size_t ref = index_of(sets[s], opt.ratio_to);
      for (std::size_t p = 0; p < sets[s].rows.size(); ++p) {
        o << (p ? ",\n     " : "\n     ") << '"' << sets[s].rows[p].predictor << "\": {";
        for (const bool t : {false, true}) {
          if (t && row0(v, s, p).mse_true.empty()) continue;
          const Cell c = cell(v, s, p, ref, t, opt.metrics);
          o << (t ? ",\n      " : "\n      ") << (t ? "\"true\"" : "\"filtered\"") << ": {";
          for (const bool ratio : {false, true}) {
            o << (ratio ? ", " : "") << (ratio ? "\"ratio\"" : "\"mse\"") << ": {";
            const auto& st = ratio ? c.ratio : c.mse;
            for (std::size_t m = 0; m < st.size(); ++m) {
              o << (m ? ", " : "") << '"' << opt.metrics[m].key()
                << "\": {\"mean\": " << num(st[m].mean) << ", \"sd\": " << num(st[m].sd)
                << ", \"n\": " << st[m].values.size() << ", \"values\": [";
              for (std::size_t k = 0; k < st[m].values.size(); ++k)
                o << (k ? ", " : "") << num(st[m].values[k]);
              o << "]}";
            }
            o << "}";
          }
          o << "}";
        }
        o << "}";
      }
      o << "}";
    }
    o << "}}";
  }
  o << "}\n}\n";
}

bool parse_int(const std::string& s, int lo, int hi, int& out) {
  std::size_t used = 0;
  try {
    out = std::stoi(s, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == s.size() && out >= lo && out <= hi;
}

int fail_usage(const std::string& msg) {
  std::fprintf(stderr, "tandem-lab aggregate: %s\n%s", msg.c_str(), kUsage);
  return 2;
}

int run_aggregate(int argc, char** argv) {
  Options opt;
  std::string horizons = "1,10,25,50,100", mean_h = "1-50";
  std::vector<std::pair<std::string, std::pair<std::string, std::string>>> specs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a.rfind("--", 0) == 0) {
      if (a != "--out" && a != "--horizons" && a != "--mean-h" && a != "--ratio-to" &&
          a != "--note")
        return fail_usage("unknown option '" + a + "'");
      if (i + 1 >= argc) return fail_usage("option " + a + " needs a value");
      const std::string val = argv[++i];
      (a == "--out"        ? opt.out
       : a == "--horizons" ? horizons
       : a == "--mean-h"   ? mean_h
       : a == "--ratio-to" ? opt.ratio_to
                           : opt.note) = val;
      continue;
    }
    const std::size_t eq = a.find('='), slash = a.find('/');
    if (eq == std::string::npos || slash == std::string::npos || slash == 0 || slash + 1 >= eq ||
        eq + 1 >= a.size())
      return fail_usage("run '" + a + "': expected VARIANT/RUN=RESULTS_JSON");
    specs.push_back({a.substr(0, slash), {a.substr(slash + 1, eq - slash - 1), a.substr(eq + 1)}});
  }
  if (opt.out.empty()) return fail_usage("missing required option --out");
  if (specs.empty())
    return fail_usage("no run given, expected at least one VARIANT/RUN=RESULTS_JSON");
  int need_h = 1;
  std::stringstream hs(horizons);
  for (std::string tok; std::getline(hs, tok, ',');) {
    Metric m;
    if (!parse_int(tok, 1, 100000, m.from_h))
      return fail_usage("--horizons '" + horizons + "': expected comma-separated horizons >= 1");
    m.to_h = m.from_h;
    opt.metrics.push_back(m);
    need_h = std::max(need_h, m.to_h);
  }
  if (opt.metrics.empty()) return fail_usage("--horizons: expected at least one horizon");
  {
    Metric m;
    const std::size_t dash = mean_h.find('-');
    if (dash == std::string::npos || !parse_int(mean_h.substr(0, dash), 1, 100000, m.from_h) ||
        !parse_int(mean_h.substr(dash + 1), m.from_h + 1, 100000, m.to_h))
      return fail_usage("--mean-h '" + mean_h + "': expected A-B with 1 <= A < B");
    opt.metrics.push_back(m);
    need_h = std::max(need_h, m.to_h);
  }
  std::vector<Variant> variants;
  try {
    for (const auto& [variant, run] : specs) {
      std::size_t k = 0;
      while (k < variants.size() && variants[k].name != variant) ++k;
      if (k == variants.size()) variants.push_back({variant, {}});
      for (const Run& r : variants[k].runs)
        if (r.label == run.first)
          throw AggregateError("run '" + variant + "/" + run.first + "' given twice");
      variants[k].runs.push_back(read_run(run.first, run.second));
    }
    for (const Variant& v : variants) check_same_layout(v, opt.ratio_to, need_h);
  } catch (const AggregateError& e) {
    std::fprintf(stderr, "tandem-lab aggregate: %s\n", e.what());
    return 1;
  }
  for (const char* name : {"sweep.json", "sweep.md"}) {
    const std::string path = opt.out + "/" + name;
    std::ofstream f(path);
    if (f) (std::string(name) == "sweep.json" ? write_json : write_md)(f, variants, opt);
    if (!f) {
      std::fprintf(stderr,
                   "tandem-lab aggregate: %s: cannot write, expected a writable --out DIR\n",
                   path.c_str());
      return 1;
    }
  }
  for (const Variant& v : variants)
    std::fprintf(stderr, "aggregate: variant %s: %s\n", v.name.c_str(),
                 runs_text(v.runs.size()).c_str());
  std::printf("aggregate: wrote %s/sweep.json and %s/sweep.md\n", opt.out.c_str(), opt.out.c_str());
  return 0;
}

const Registrar kRegistrar{Command{
    "aggregate", "mean +- sd over a seed sweep's evals: sweep.json, sweep.md", run_aggregate}};

}  // namespace
}  // namespace tandem::lab
