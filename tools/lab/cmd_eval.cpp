// tandem-lab eval: the runtime predictors (float MLP with reuse, fixed-point MLP, poly-8,
// constant velocity), the engineer's baselines (constant acceleration, Kalman CV and CA, a
// polynomial of fitted degree and span; parameters fitted on the training dyads only) and the
// predictor the firmware builds from a config (with its run-time guard) on every stride-th window
// of the train and validation dyads (or of all trials with
// --whole), clean and with encoder/odometry-level noise; results.json, CSVs, plots.
// The `runtime` row is built by the firmware's own config loader and predictor factory
// (tandem_app), not by a copy of them here, so it cannot drift from what `tandem run` executes;
// tools/data stays free of the app (and of yaml) and only takes a factory.
#include <chrono>
#include <cstdio>
#include <memory>
#include <set>
#include <utility>

#include "app/config.hpp"
#include "app/predictor_factory.hpp"
#include "tools/data/args.hpp"
#include "tools/data/eval.hpp"
#include "tools/lab/lab.hpp"

namespace tandem::lab {
namespace {

constexpr const char* kUsage =
    "usage: tandem-lab eval --data DIR --model MODEL --out OUTDIR [--whole] [--stride 10]\n"
    "                       [--threads 2] [--noise-mm 1.0] [--split-seed 1] [--noise-seed 1]\n"
    "                       [--config config/sim.yaml | --no-runtime] [--sets test,test_noise]\n"
    "  --config FILE the 'runtime' row: the predictor exactly as the firmware builds it from FILE\n"
    "                with MODEL as its model.path (FILE's model.predictor and model.guard; asked\n"
    "                for a 50-step prediction after every sample, as the tick does), so the row\n"
    "                scores the evaluated model as the firmware would run it. --no-runtime: omit "
    "it\n"
    "  --whole       evaluate all trials of DIR as one set 'all' (data from elsewhere)\n"
    "  --sets LIST   only these sets (train, val, val_noise, test, test_noise; all, all_noise)\n"
    "  --stride N    score every N-th window (1 = all windows; 10 = every 50 ms)\n"
    "  --noise-mm S  std of white noise added per axis to the handle position before the\n"
    "                causal filter for the *_noise sets (encoder/odometry level, default 1 mm)\n"
    "  --split-seed  dyad split seed, must match 'tandem-lab train --split-seed' (default 1)\n"
    "  baselines const_accel, kalman_cv, kalman_ca, poly_fit: Kalman q/r and the polynomial's "
    "degree\n"
    "                and span are chosen on the training dyads (clean inputs for the clean sets,\n"
    "                noisy for *_noise; mean velocity MSE h 1..50, every 20th window); with\n"
    "                --whole there is nothing to train on and fixed defaults are used\n"
    "  targets: 'mse' against the causal filter's velocity of the following samples (what the\n"
    "                robot measures, ~30 ms late), 'mse_true' against the true velocity: exact "
    "for\n"
    "                trials with vx_true_mps.. columns (synth), else a zero-phase velocity "
    "(forward-\n"
    "                backward Butterworth-2 at the filter's 8 Hz + central difference)\n"
    "  writes OUTDIR/results.json {set: {predictor: {mse: [100], mse_true: [100]}}, true_target: "
    "{set:\n"
    "  {exact_trials, zero_phase_trials}}, baseline_fit: {...}}, mse_<set>.csv, "
    "mse_true_<set>.csv,\n"
    "  trace_*.csv and, with gnuplot, mse_vs_horizon.png and predictions.png\n";

double mean(const std::array<double, est::kMaxHorizon>& v, int from_h, int to_h) {
  double s = 0;
  for (int h = from_h; h <= to_h; ++h) s += v[static_cast<std::size_t>(h - 1)];
  return s / (to_h - from_h + 1);
}

// The trace trial: a hallway trial of the evaluated (validation) dyads if there is one, since
// it has walking, turns and pauses; else the longest trial.
const data::TrialSamples& pick_trace(const data::Dataset& ds, const data::EvalResult& r) {
  const std::set<int> val(r.val_dyads.begin(), r.val_dyads.end());
  const data::TrialSamples* best = &ds.trials.front();
  for (const auto& t : ds.trials) {
    if (!val.empty() && val.count(t.dyad) == 0) continue;
    if (t.task == "hallway_left") return t;
    if (t.samples.size() > best->samples.size()) best = &t;
  }
  return *best;
}

int run_eval(int argc, char** argv) {
  data::Args args(argc, argv,
                  {"data", "model", "out", "stride", "threads", "noise-mm", "split-seed", "noise-seed", "config", "sets"},
                  {"whole", "no-runtime"});
  if (args.help()) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  args.require("data");
  args.require("model");
  args.require("out");
  data::EvalOptions o;
  o.true_targets = true;  // "mse" against the causal filter's velocity, "mse_true" the true one
  o.whole = args.has("whole");
  o.stride = static_cast<int>(args.integer("stride", 10, 1, 100000));
  o.threads = static_cast<int>(args.integer("threads", 2, 1, 64));
  o.noise_m = 1e-3 * args.number("noise-mm", 1.0, 0.0, 1000.0);
  o.split_seed = static_cast<std::uint64_t>(args.integer("split-seed", 1, 0, INT64_MAX));
  o.noise_seed = static_cast<std::uint64_t>(args.integer("noise-seed", 1, 0, INT64_MAX));
  if (args.has("sets")) {
    static const std::set<std::string> kKnown = {"train", "val", "val_noise", "test", "test_noise", "all", "all_noise"};
    const std::string list = args.text("sets");
    std::size_t from = 0;
    while (from <= list.size()) {
      const std::size_t comma = std::min(list.find(',', from), list.size());
      const std::string name = list.substr(from, comma - from);
      if (kKnown.count(name) == 0) {
        std::fprintf(stderr, "tandem-lab eval: --sets: '%s', expected a comma-separated list of train, val, "
                     "val_noise, test, test_noise (or all, all_noise with --whole)\n%s", name.c_str(), kUsage);
        return 2;
      }
      o.only_sets.push_back(name);
      from = comma + 1;
    }
  }
  if (!args.ok()) {
    std::fprintf(stderr, "tandem-lab eval: %s\n%s", args.error().c_str(), kUsage);
    return 2;
  }
  const est::ModelLoad loaded = est::load_model(args.text("model"));
  if (!loaded) {
    std::fprintf(stderr, "tandem-lab eval: %s\n", loaded.error.c_str());
    return 1;
  }
  if (!args.has("no-runtime")) {
    const std::string path = args.has("config") ? args.text("config") : std::string("config/sim.yaml");
    app::ConfigResult cfg = app::load_config_file(path);
    // The evaluated model, run the way FILE runs its own (a leave-one-out model, a candidate).
    if (cfg.ok()) cfg.config.model.path = args.text("model");
    if (!cfg.ok()) {
      for (const auto& e : cfg.errors) std::fprintf(stderr, "tandem-lab eval: %s\n", e.c_str());
      return 1;
    }
    app::PredictorBundle probe;
    std::string error;
    if (!app::make_predictor(cfg.config.model, probe, error)) {
      std::fprintf(stderr, "tandem-lab eval: %s: %s\n", path.c_str(), error.c_str());
      return 1;
    }
    std::fprintf(stderr, "eval: runtime = %s %s from %s\n", app::to_string(cfg.config.model.predictor),
                 probe.model_description.c_str(), path.c_str());
    const app::ModelConfig model = cfg.config.model;
    o.runtime = [model]() -> std::shared_ptr<est::Predictor> {
      auto bundle = std::make_shared<app::PredictorBundle>();
      std::string e;
      // Already built once above from the same file: a failure now is the file changing under us.
      if (!app::make_predictor(model, *bundle, e)) throw data::DataError("runtime predictor: " + e);
      return std::shared_ptr<est::Predictor>(bundle, bundle->predictor.get());
    };
  }
  const auto t0 = std::chrono::steady_clock::now();
  try {
    data::PreprocessOptions pre;
    pre.include_test = true;  // evaluation is the one place the test dyads are read
    const data::Dataset ds = data::load_dataset(args.text("data"), pre);
    std::fprintf(stderr, "eval: %zu trial segments, %zu samples (%d bad trials dropped)\n", ds.trials.size(),
                 ds.total_samples(), ds.dropped_bad);
    const data::EvalResult r = data::evaluate(ds, *loaded.model, o, [&](const std::string& set, std::size_t done,
                                                                        std::size_t total) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::fprintf(stderr, "\reval: %-9s %8zu/%zu windows  %5.1f%%  %6.0f s", set.c_str(), done, total,
                   total ? 100.0 * static_cast<double>(done) / static_cast<double>(total) : 100.0, el);
      if (done == total) std::fputc('\n', stderr);
      std::fflush(stderr);
    });
    const std::string note =
        data::write_outputs(args.text("out"), r, data::trace_predictions(pick_trace(ds, r), *loaded.model));
    if (!note.empty()) std::fprintf(stderr, "eval: %s\n", note.c_str());
    for (const auto& [label, c] : {std::pair{"clean", &r.clean}, std::pair{"noisy", &r.noisy}}) {
      const data::BaselineParams& b = c->params;
      std::printf(
          "baselines (%s, %s): kalman_cv q=%.3g r=%.3g, kalman_ca q=%.3g r=%.3g, poly_fit degree "
          "%d span %d\n",
          label, c->fit ? "fitted on train" : "not fitted", b.cv.q_psd, b.cv.r_var_mps2, b.ca.q_psd,
          b.ca.r_var_mps2, b.poly_degree, b.poly_span_samples);
    }
    std::printf("%-10s %-11s %9s %12s %12s %12s", "set", "predictor", "windows", "mse@h10",
                "mse@h50", "mean1-50");
    std::printf(" %9s %12s %9s\n", "x_cv1-50", "true1-50", "x_cv_true");
    for (const auto& s : r.sets) {
      const double cv = mean(s.mse[3], 1, 50);
      const auto rows_true = data::curves_true(s);  // same order as curves(s)
      const double cv_true = rows_true.empty() ? 0.0 : mean(*rows_true[3].second, 1, 50);
      const auto rows = data::curves(s);
      for (std::size_t i = 0; i < rows.size(); ++i) {
        const auto& curve = *rows[i].second;
        std::printf("%-10s %-11s %9zu %12.6g %12.6g %12.6g %9.4f", s.name.c_str(), rows[i].first,
                    s.windows, curve[9], curve[49], mean(curve, 1, 50), mean(curve, 1, 50) / cv);
        if (rows_true.empty()) {
          std::printf("\n");
          continue;
        }
        const double m_true = mean(*rows_true[i].second, 1, 50);
        std::printf(" %12.6g %9.4f\n", m_true, m_true / cv_true);
      }
    }
    for (const auto& s : r.sets) {
      if (s.true_target)
        std::printf(
            "true target %-10s: %zu trial segments exact (synthetic), %zu zero-phase filtered\n",
            s.name.c_str(), s.true_target->exact_trials, s.true_target->zero_phase_trials);
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("eval: %.1f s, results in %s/results.json\n", secs, args.text("out").c_str());
  } catch (const data::DataError& e) {
    std::fprintf(stderr, "\ntandem-lab eval: %s\n", e.what());
    return 1;
  }
  return 0;
}

const Registrar kRegistrar{Command{"eval", "runtime predictors on dataset windows: results.json, CSV, plots", run_eval}};

}  // namespace
}  // namespace tandem::lab
