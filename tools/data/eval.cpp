#include "tools/data/eval.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include "estimator/baselines.hpp"
#include "estimator/iterated_predictor.hpp"
#include "estimator/kalman.hpp"
#include "estimator/mlp_fixed.hpp"
#include "hal/sim/rng.hpp"

namespace tandem::data {
namespace {

using Curve = std::array<double, est::kMaxHorizon>;
using Curves = std::array<Curve, kPredictors + kBaselines>;

// One thread's set of runtime predictors, in kPredictorNames then kBaselineNames order, and the
// optional firmware-built one.
struct Bank {
  Bank(const est::ModelFile& model, const est::FixedMlp& fixed, const RuntimeFactory& make_runtime,
       const BaselineParams& b)
      : mlp_float(model.weights),
        mlp_fixed(fixed),
        kalman_cv(b.cv),
        kalman_ca(b.ca),
        poly_fit(b.poly_degree, b.poly_span_samples),
        runtime(make_runtime ? make_runtime() : nullptr) {}
  est::FloatIteratedPredictor mlp_float;
  est::FixedIteratedPredictor mlp_fixed;
  est::Poly8Predictor poly8;
  est::ConstVelPredictor const_vel;
  est::ConstAccelPredictor const_accel;
  est::KalmanCvPredictor kalman_cv;
  est::KalmanCaPredictor kalman_ca;
  est::PolyPredictor poly_fit;
  std::shared_ptr<est::Predictor> runtime;
  std::array<est::Predictor*, kPredictors + kBaselines> all() {
    return {&mlp_float,   &mlp_fixed, &poly8,     &const_vel,
            &const_accel, &kalman_cv, &kalman_ca, &poly_fit};
  }
};

// Squared-error sums of one trial against one target: every predictor, and the runtime one.
struct Sums {
  Curves pred{};
  Curve runtime{};
};

// Adds the squared velocity error of `out` against the targets after sample k to `curve`.
// Target: est::Sample (filtered velocity in channels 0-2) or Vec3 (true velocity).
template <class Target>
void add_errors(const est::Prediction& out, const std::vector<Target>& targets, std::size_t k,
                Curve& curve) {
  for (std::size_t h = 0; h < static_cast<std::size_t>(est::kMaxHorizon); ++h) {
    const Target& t = targets[k + 1 + h];
    double e2 = 0;
    for (std::size_t c = 0; c < 3; ++c) {
      const double e = static_cast<double>(out[h][c]) - static_cast<double>(t[c]);
      e2 += e * e;
    }
    curve[h] += e2;
  }
}

// Streams `inputs` through every predictor and scores each stride-th full window against the
// clean `targets` that follow it and, when `truth` is given, against the true velocities that
// follow it (the same predictions, so both targets see identical windows). The runtime
// predictor also predicts (unscored, kHorizon) after every other sample, as the tick does.
// Returns the number of windows scored.
std::size_t score_trial(Bank& bank, const std::vector<est::Sample>& inputs,
                        const std::vector<est::Sample>& targets, const std::vector<Vec3>* truth,
                        int stride, Sums& sum, Sums& sum_true) {
  auto preds = bank.all();
  for (est::Predictor* p : preds) p->reset();
  est::Predictor* runtime = bank.runtime.get();
  if (runtime != nullptr) runtime->reset();
  est::Prediction out{};
  std::size_t windows = 0;
  const std::size_t n = inputs.size();
  for (std::size_t k = 0; k < n; ++k) {
    for (est::Predictor* p : preds) p->push(inputs[k]);
    if (runtime != nullptr) runtime->push(inputs[k]);
    if (k + 1 < static_cast<std::size_t>(est::kWindow)) continue;
    if (runtime != nullptr && !runtime->ready())
      throw DataError(std::string("runtime predictor ") + runtime->name() + ": not ready after a full window");
    const std::size_t start = k + 1 - est::kWindow;
    if (start % static_cast<std::size_t>(stride) != 0 || k + est::kMaxHorizon >= n) {
      if (runtime != nullptr) runtime->predict(est::kHorizon, out);
      continue;
    }
    ++windows;
    for (std::size_t p = 0; p < preds.size(); ++p) {
      preds[p]->predict(est::kMaxHorizon, out);
      add_errors(out, targets, k, sum.pred[p]);
      if (truth != nullptr) add_errors(out, *truth, k, sum_true.pred[p]);
    }
    if (runtime != nullptr) {
      runtime->predict(est::kMaxHorizon, out);
      add_errors(out, targets, k, sum.runtime);
      if (truth != nullptr) add_errors(out, *truth, k, sum_true.runtime);
    }
  }
  return windows;
}

std::size_t count_windows(const Dataset& ds, const std::vector<std::size_t>& trials, int stride) {
  std::size_t n = 0;
  for (std::size_t i : trials) {
    const std::size_t len = ds.trials[i].samples.size();
    const std::size_t need = est::kWindow + est::kMaxHorizon;
    if (len >= need) n += (len - need) / static_cast<std::size_t>(stride) + 1;
  }
  return n;
}

SetResult eval_set(const std::string& name, const Dataset& ds,
                   const std::vector<std::size_t>& trials, bool noisy, const est::ModelFile& model,
                   const est::FixedMlp& fixed, const BaselineParams& baselines,
                   const EvalOptions& o, const EvalProgress& progress) {
  std::vector<Sums> per_trial(trials.size()), per_trial_true(trials.size());
  std::vector<std::size_t> per_windows(trials.size(), 0);
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done_windows{0};
  const std::size_t total = count_windows(ds, trials, o.stride);
  std::mutex progress_mutex;
  auto worker = [&] {
    auto bank = std::make_unique<Bank>(model, fixed, o.runtime, baselines);
    for (std::size_t j = next++; j < trials.size(); j = next++) {
      const TrialSamples& t = ds.trials[trials[j]];
      per_trial[j] = Sums{};
      per_trial_true[j] = Sums{};
      const std::uint64_t seed = sim::Rng::mix(o.noise_seed, trials[j]);
      if (o.true_targets && t.velocity_true_mps.size() != t.samples.size())
        throw DataError(t.file +
                        ": no true velocity per sample, expected a trial from load_dataset");
      const std::vector<Vec3>* truth = o.true_targets ? &t.velocity_true_mps : nullptr;
      per_windows[j] = noisy ? score_trial(*bank, noisy_samples(t, o.noise_m, seed), t.samples,
                                           truth, o.stride, per_trial[j], per_trial_true[j])
                             : score_trial(*bank, t.samples, t.samples, truth, o.stride,
                                           per_trial[j], per_trial_true[j]);
      const std::size_t d = done_windows += per_windows[j];
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(name, d, total);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < o.threads; ++i) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();

  // Merge in trial order so the result does not depend on thread scheduling.
  SetResult r;
  r.name = name;
  for (std::size_t j = 0; j < trials.size(); ++j) r.windows += per_windows[j];
  const double denom = 3.0 * static_cast<double>(std::max<std::size_t>(r.windows, 1));
  const auto merge = [&](const std::vector<Sums>& sums, auto& mse, auto& baseline_mse,
                         auto& runtime_mse) {
    Curve runtime{};
    for (std::size_t j = 0; j < trials.size(); ++j) {
      for (std::size_t h = 0; h < static_cast<std::size_t>(est::kMaxHorizon); ++h) {
        for (std::size_t p = 0; p < kPredictors; ++p) mse[p][h] += sums[j].pred[p][h];
        for (std::size_t b = 0; b < kBaselines; ++b)
          baseline_mse[b][h] += sums[j].pred[kPredictors + b][h];
        runtime[h] += sums[j].runtime[h];
      }
    }
    for (auto& curve : mse) {
      for (double& v : curve) v /= denom;
    }
    for (auto& curve : baseline_mse) {
      for (double& v : curve) v /= denom;
    }
    if (o.runtime) {
      for (double& v : runtime) v /= denom;
      runtime_mse = runtime;
    }
  };
  merge(per_trial, r.mse, r.baseline_mse, r.runtime_mse);
  if (o.true_targets) {
    TrueTargetResult tt;
    merge(per_trial_true, tt.mse, tt.baseline_mse, tt.runtime_mse);
    for (std::size_t i : trials)
      ++(ds.trials[i].velocity_true_exact ? tt.exact_trials : tt.zero_phase_trials);
    r.true_target = std::move(tt);
  }
  return r;
}

// JSON has no NaN/Infinity: a diverged predictor is reported as a huge finite number.
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", std::isfinite(v) ? v : 1e300);
  return buf;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') q += "'\\''";
    else q += c;
  }
  return q + "'";
}

void write_file(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw DataError(path + ": cannot create file, expected a writable directory");
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok) throw DataError(path + ": write failed");
}

}  // namespace

std::vector<std::pair<const char*, const std::array<double, est::kMaxHorizon>*>> curves(const SetResult& s) {
  std::vector<std::pair<const char*, const std::array<double, est::kMaxHorizon>*>> rows;
  for (std::size_t p = 0; p < kPredictors; ++p) rows.emplace_back(kPredictorNames[p], &s.mse[p]);
  for (std::size_t b = 0; b < kBaselines; ++b)
    rows.emplace_back(kBaselineNames[b], &s.baseline_mse[b]);
  if (s.runtime_mse) rows.emplace_back(kRuntimeName, &*s.runtime_mse);
  return rows;
}

std::vector<std::pair<const char*, const std::array<double, est::kMaxHorizon>*>> curves_true(
    const SetResult& s) {
  std::vector<std::pair<const char*, const std::array<double, est::kMaxHorizon>*>> rows;
  if (!s.true_target) return rows;
  const TrueTargetResult& t = *s.true_target;
  for (std::size_t p = 0; p < kPredictors; ++p) rows.emplace_back(kPredictorNames[p], &t.mse[p]);
  for (std::size_t b = 0; b < kBaselines; ++b)
    rows.emplace_back(kBaselineNames[b], &t.baseline_mse[b]);
  if (t.runtime_mse) rows.emplace_back(kRuntimeName, &*t.runtime_mse);
  return rows;
}

EvalResult evaluate(const Dataset& ds, const est::ModelFile& model, const EvalOptions& o,
                    const EvalProgress& progress) {
  if (const std::string e = est::validate_model(model); !e.empty()) throw DataError("model: " + e);
  auto fixed = std::make_unique<est::FixedMlp>();
  if (const std::string e = fixed->init(model); !e.empty()) throw DataError("model (fixed point): " + e);
  EvalOptions opt = o;
  opt.stride = std::max(1, o.stride);
  opt.threads = std::clamp(o.threads, 1, 64);
  EvalResult res;
  const auto wanted = [&](const char* name) {
    const auto& only = opt.only_sets;
    return only.empty() || std::find(only.begin(), only.end(), name) != only.end();
  };
  const auto add = [&](const char* name, const std::vector<std::size_t>& trials, bool noisy) {
    if (wanted(name))
      res.sets.push_back(eval_set(name, ds, trials, noisy, model, *fixed,
                                  noisy ? res.noisy.params : res.clean.params, opt, progress));
  };
  if (opt.whole) {
    res.clean.params = res.noisy.params = opt.whole_baselines;
    std::vector<std::size_t> all(ds.trials.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
    add("all", all, false);
    add("all_noise", all, true);
    return res;
  }
  const Split split = split_by_dyad(ds, opt.split_seed, 0.75);
  res.train_dyads = split.train_dyads;
  res.val_dyads = split.val_dyads;
  // The baselines' parameters come from the training split alone, before any set is scored.
  FitOptions fit = opt.fit;
  fit.threads = opt.threads;
  const auto fit_on_train = [&](BaselineChoice& choice, double noise_m) {
    choice.fit = fit_baselines(training_series(ds, split.train, noise_m, opt.noise_seed), fit);
    choice.params = choice.fit->params();
  };
  if (wanted("train") || wanted("val") || wanted("test")) fit_on_train(res.clean, 0.0);
  if (wanted("val_noise") || wanted("test_noise")) fit_on_train(res.noisy, opt.noise_m);
  add("train", split.train, false);
  add("val", split.val, false);
  add("val_noise", split.val, true);
  if (!split.test.empty()) {
    res.test_dyads = split.test_dyads;
    add("test", split.test, false);
    add("test_noise", split.test, true);
  }
  return res;
}

std::string results_json(const EvalResult& r) {
  std::ostringstream s;
  s << "{";
  for (std::size_t i = 0; i < r.sets.size(); ++i) {
    s << (i ? ",\n " : "\n ") << '"' << r.sets[i].name << "\": {";
    const auto rows = curves(r.sets[i]);
    const auto rows_true = curves_true(r.sets[i]);  // same order, or empty
    const auto curve = [&](const std::array<double, est::kMaxHorizon>& c) {
      for (std::size_t h = 0; h < c.size(); ++h) s << (h ? ", " : "") << num(c[h]);
    };
    for (std::size_t p = 0; p < rows.size(); ++p) {
      s << (p ? ",\n  " : "\n  ") << '"' << rows[p].first << "\": {\"mse\": [";
      curve(*rows[p].second);
      if (!rows_true.empty()) {
        s << "], \"mse_true\": [";
        curve(*rows_true[p].second);
      }
      s << "]}";
    }
    s << "}";
  }
  // What "mse_true" was scored against, per set (a key of its own: sets hold predictors only).
  bool any_true = false;
  for (const SetResult& set : r.sets) any_true = any_true || set.true_target.has_value();
  if (any_true) {
    s << (r.sets.empty() ? "\n " : ",\n ") << "\"true_target\": {";
    bool first = true;
    for (const SetResult& set : r.sets) {
      if (!set.true_target) continue;
      s << (first ? "\n  " : ",\n  ") << '"' << set.name
        << "\": {\"exact_trials\": " << set.true_target->exact_trials
        << ", \"zero_phase_trials\": " << set.true_target->zero_phase_trials << "}";
      first = false;
    }
    s << "}";
  }
  s << (r.sets.empty() ? "\n " : ",\n ") << "\"baseline_fit\": {";
  const auto choice = [&](const char* name, const BaselineChoice& c) {
    const BaselineParams& p = c.params;
    s << "\n  \"" << name << "\": {\"fitted\": " << (c.fit ? 1 : 0);
    if (c.fit) s << ", \"windows\": " << c.fit->windows;
    const auto kalman = [&](const char* key, const est::KalmanNoise& n, const KalmanFit* f) {
      s << ",\n   \"" << key << "\": {\"q_psd\": " << num(n.q_psd)
        << ", \"r_var_mps2\": " << num(n.r_var_mps2)
        << ", \"q_over_r\": " << num(n.q_psd / n.r_var_mps2);
      if (f != nullptr) s << ", \"fit_mse\": " << num(f->mse);
      s << "}";
    };
    kalman("kalman_cv", p.cv, c.fit ? &c.fit->cv : nullptr);
    kalman("kalman_ca", p.ca, c.fit ? &c.fit->ca : nullptr);
    s << ",\n   \"poly_fit\": {\"degree\": " << p.poly_degree
      << ", \"span_samples\": " << p.poly_span_samples;
    if (c.fit) s << ", \"fit_mse\": " << num(c.fit->poly.mse);
    s << "}}";
  };
  choice("clean", r.clean);
  s << ",";
  choice("noisy", r.noisy);
  s << ",\n  \"train_dyads\": [";
  for (std::size_t i = 0; i < r.train_dyads.size(); ++i) s << (i ? ", " : "") << r.train_dyads[i];
  s << "]}\n}\n";
  return s.str();
}

PredictionTrace trace_predictions(const TrialSamples& trial, const est::ModelFile& model, double every_s) {
  PredictionTrace tr;
  tr.file = trial.file;
  tr.task = trial.task;
  tr.measured = trial.samples;
  est::FloatIteratedPredictor p(model.weights);
  const auto every = static_cast<std::size_t>(std::max(1.0, std::round(every_s / est::kSamplePeriodS)));
  for (std::size_t k = 0; k < trial.samples.size(); ++k) {
    p.push(trial.samples[k]);
    if (!p.ready() || (k + 1) % every != 0 || k + est::kHorizon >= trial.samples.size()) continue;
    est::Prediction out{};
    p.predict(est::kHorizon, out);
    tr.starts.push_back(k);
    tr.predicted.push_back(out);
  }
  return tr;
}

std::string write_outputs(const std::string& out_dir, const EvalResult& r, const PredictionTrace& tr) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw DataError(out_dir + ": cannot create directory (" + ec.message() + ")");
  const std::string dir = out_dir + "/";
  write_file(dir + "results.json", results_json(r));
  for (const SetResult& s : r.sets) {
    std::ostringstream c;
    const auto rows = curves(s);
    c << "horizon";
    for (const auto& row : rows) c << ',' << row.first;
    c << '\n';
    for (std::size_t h = 0; h < static_cast<std::size_t>(est::kMaxHorizon); ++h) {
      c << h + 1;
      for (const auto& row : rows) c << ',' << (*row.second)[h];
      c << '\n';
    }
    write_file(dir + "mse_" + s.name + ".csv", c.str());
    if (!s.true_target) continue;
    // The true-target curves in a file of their own: mse_<set>.csv keeps its columns.
    std::ostringstream t;
    const auto rows_true = curves_true(s);
    t << "horizon";
    for (const auto& row : rows_true) t << ',' << row.first;
    t << '\n';
    for (std::size_t h = 0; h < static_cast<std::size_t>(est::kMaxHorizon); ++h) {
      t << h + 1;
      for (const auto& row : rows_true) t << ',' << (*row.second)[h];
      t << '\n';
    }
    write_file(dir + "mse_true_" + s.name + ".csv", t.str());
  }
  {
    std::ostringstream m, p;
    m << "t_s,vx_mps,vy_mps,vz_mps\n";
    for (std::size_t k = 0; k < tr.measured.size(); ++k) {
      m << static_cast<double>(k) * est::kSamplePeriodS << ',' << tr.measured[k][0] << ','
        << tr.measured[k][1] << ',' << tr.measured[k][2] << '\n';
    }
    // One block per prediction (blank line between blocks) so gnuplot draws separate segments.
    p << "start_s,t_s,vx_mps,vy_mps,vz_mps\n";
    for (std::size_t i = 0; i < tr.starts.size(); ++i) {
      const double t0 = static_cast<double>(tr.starts[i]) * est::kSamplePeriodS;
      for (std::size_t h = 0; h < static_cast<std::size_t>(est::kHorizon); ++h) {
        p << t0 << ',' << t0 + static_cast<double>(h + 1) * est::kSamplePeriodS << ','
          << tr.predicted[i][h][0] << ',' << tr.predicted[i][h][1] << ',' << tr.predicted[i][h][2] << '\n';
      }
      p << '\n';
    }
    write_file(dir + "trace_measured.csv", m.str());
    write_file(dir + "trace_predicted.csv", p.str());
  }
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0)
    return "plots skipped: gnuplot not found (install gnuplot-nox); CSV files written";

  std::ostringstream g;
  g << "set terminal pngcairo size 1500,450 font ',10' noenhanced\nset output " << shell_quote(dir + "mse_vs_horizon.png")
    << "\nset datafile separator ','\nset key autotitle columnhead top left\nset logscale y\n"
       "set format y '%.0e'\nset xlabel 'horizon [steps of 5 ms]'\nset ylabel 'MSE velocity [(m/s)^2]'\n"
       "set grid\nset multiplot layout 1,"
    << r.sets.size() << '\n';
  for (const SetResult& s : r.sets) {
    g << "set title '" << s.name << " (" << s.windows << " windows)'\nplot for [c=2:" << curves(s).size() + 1 << "] "
      << shell_quote(dir + "mse_" + s.name + ".csv") << " using 1:c with lines lw 2\n";
  }
  g << "unset multiplot\n";
  write_file(dir + "mse_vs_horizon.gp", g.str());

  std::ostringstream q;
  q << "set terminal pngcairo size 1500,900 font ',10' noenhanced\nset output " << shell_quote(dir + "predictions.png")
    << "\nset datafile separator ','\nset grid\nset xlabel 't [s]'\nset multiplot layout 3,1 title '"
    << tr.task << ": measured velocity and 50-step mlp_float predictions every second'\n";
  const char* axes[3] = {"x", "y", "z"};
  for (int c = 0; c < 3; ++c) {
    q << "set ylabel 'v_" << axes[c] << " [m/s]'\nplot " << shell_quote(dir + "trace_measured.csv") << " using 1:"
      << c + 2 << " skip 1 with lines lc rgb '#404040' title 'measured', "
      << shell_quote(dir + "trace_predicted.csv") << " using 2:" << c + 3
      << " skip 1 with lines lw 2 lc rgb '#d62728' title 'predicted'\n";
  }
  q << "unset multiplot\n";
  write_file(dir + "predictions.gp", q.str());
  std::string note;
  for (const char* gp : {"mse_vs_horizon.gp", "predictions.gp"}) {
    const std::string cmd = "gnuplot " + shell_quote(dir + gp) + " 2>" + shell_quote(dir + "gnuplot.log");
    if (std::system(cmd.c_str()) != 0) note += std::string("gnuplot failed on ") + gp + " (see gnuplot.log); ";
  }
  return note;
}

}  // namespace tandem::data
