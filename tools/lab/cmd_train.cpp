// tandem-lab train: load + split + z-score the dyad data, train the intent MLP with libtorch
// (engel stages or multi-step rollout), export the model file (float + fixed point + scaler).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "tools/lab/lab.hpp"

#ifdef TANDEM_HAVE_TORCH
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <vector>

#include "estimator/model_file.hpp"
#include "estimator/quant.hpp"
#include "tools/data/dataset.hpp"
#include "tools/train/sources.hpp"
#include "tools/train/trainer.hpp"
#endif

namespace tandem::lab {
namespace {

constexpr const char* kUsage =
    "usage: tandem-lab train --data DIR[:WEIGHT] [--data DIR[:WEIGHT] ...] --out MODEL [options]\n"
    "  --data DIR[:WEIGHT]      a data set (tools/data/FORMAT.md), repeatable; WEIGHT (finite > "
    "0,\n"
    "                           default 1) is the source's share of the training windows sampled\n"
    "                           per batch, of the linear start's least-squares fit and of the\n"
    "                           validation metric's windows, whatever its number of windows:\n"
    "                           --data synth:0.7 --data real/all:0.3. Each source is split into\n"
    "                           train / validation by its own dyads (real data: by recording)\n"
    "  --exclude-dyads LIST     (after a --data) those dyads of that source (e.g. 3 or 0,4) are\n"
    "                           neither trained nor validated on: the leave-one-out hold-out\n"
    "  --train-only             (after a --data) all of that source's dyads train, none validate\n"
    "  --scaler weighted|first  z-score fitted on the training data weighted like the batches\n"
    "                           (default) or on the first --data source's training dyads only\n"
    "  --method engel|rollout   engel: one-step then iterated stages (default); rollout: K-step "
    "loss\n"
    "  --seed N                 network init, batch sampling and the noisy copy (default 1)\n"
    "  --split-seed N           dyad split, must match eval's (default 1)\n"
    "  --threshold X            validation-batch MSE (z units) that counts as converged (0.01)\n"
    "  --consecutive N          batches in a row under the threshold (5)\n"
    "  --max-minutes M          wall budget of the whole run, resumes included (30)\n"
    "  --max-batches N          batch budget of the whole run, resumes included; 0 = none (0).\n"
    "                           Load-independent, unlike --max-minutes: use both, the first ends "
    "it\n"
    "  --stage-batches N        budget of one stage; a stage over it ends training (20000)\n"
    "  --min-stage-batches N    batches every stage trains at least (300)\n"
    "  --max-stage K            last iterated stage, <= 50 (50); with --paper <= 200 (200)\n"
    "  --mix F                  fraction of a batch with predicted samples in it (0.5)\n"
    "  --depth upto|exact       stage k: 1..k predicted samples, or exactly k (upto)\n"
    "  --rollout-steps K        rollout: steps unrolled and back-propagated (50)\n"
    "  --rollout-batches N      rollout: batches after the one-step phase (until the budget)\n"
    "  --activation relu|tanh   hidden activation (relu; tanh needs --init persistence)\n"
    "  --init linear|persistence|const-accel|random  start weights (linear, default: the ridge\n"
    "                           least-squares one-step linear predictor, carried by 12 units per\n"
    "                           layer; persistence: the newest sample, i.e. constant velocity)\n"
    "  --input-noise-mm X       noise augmentation: a copy of the training trials with white "
    "noise\n"
    "                           of X mm on the positions (1.5x the robot's sensors), 0 = none "
    "(1.5)\n"
    "  --noisy-fraction F       share of SGD training windows fed from that copy (0.5); the\n"
    "                           linear start is always fitted on both copies 1:1\n"
    "  --freeze-linear          keep the 12 carrier units of the start fixed; the other 88 units\n"
    "                           per layer learn what the start misses (not with --init random)\n"
    "  --accel-weight X         loss weight of ax,ay,az relative to vx,vy,vz (1)\n"
    "  --eval-every N           rollout: horizon metric (and best-model pick) every N batches "
    "(250)\n"
    "  --lr X  --batch N  --threads N (1: runs repeat bit for bit)\n"
    "  --checkpoint FILE        write a checkpoint every minute and after every stage\n"
    "  --resume FILE            continue a checkpointed run (same method, activation, --init,\n"
    "                           --freeze-linear, --input-noise-mm, --noisy-fraction and the same\n"
    "                           --data sources, weights, hold-outs, --scaler and --split-seed)\n"
    "  --from-best              with --resume: start from the checkpoint's best weights, at --lr\n"
    "  --history FILE           loss history CSV (batch,stage,train_loss,val_loss)\n"
    "  --report-json FILE       the run's report: end of training, stages, MSE per horizon and\n"
    "                           its flatness (--paper: written to MODEL with .train.json anyway)\n"
    "  --quiet                  no progress line\n"
    "  --paper                  the paper's procedure instead of the shipped one: random initial\n"
    "                           weights, no noise augmentation, summed squared error (batch x 6\n"
    "                           times the mean; Adam's step does not scale with the loss, so --lr\n"
    "                           keeps its meaning), exactly k predicted steps at stage k, the\n"
    "                           current network's predictions made once per stage (a cache, see\n"
    "                           --cache-stride) and mixed with original one-step windows (--mix),\n"
    "                           no minimum batches (--threshold, --consecutive decide every\n"
    "                           stage), stages on past 50 until one does not converge within\n"
    "                           --stage-batches (or --max-stage, or --max-minutes); returns the\n"
    "                           network at the end of the last converged stage. Not with\n"
    "                           --method, --init, --freeze-linear, --input-noise-mm, --depth,\n"
    "                           --noisy-fraction, --min-stage-batches, --accel-weight,\n"
    "                           --checkpoint, --resume\n"
    "  --cache-stride N         --paper: every N-th training / validation window is rolled for\n"
    "                           a stage's cache (100: 13 862 training windows on the synthetic\n"
    "                           study; stage k costs k forward passes per window)\n";

#ifdef TANDEM_HAVE_TORCH

bool parse_long(const char* flag, const char* v, long lo, long hi, long& out) {
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  if (end == v || *end != '\0' || x < lo || x > hi) {
    std::fprintf(stderr, "tandem-lab train: %s expects an integer in [%ld, %ld], got '%s'\n", flag,
                 lo, hi, v);
    return false;
  }
  out = x;
  return true;
}

bool parse_double(const char* flag, const char* v, double lo, double hi, double& out) {
  char* end = nullptr;
  const double x = std::strtod(v, &end);
  if (end == v || *end != '\0' || !(x >= lo && x <= hi)) {
    std::fprintf(stderr, "tandem-lab train: %s expects a number in [%g, %g], got '%s'\n", flag, lo,
                 hi, v);
    return false;
  }
  out = x;
  return true;
}

// Where the command line's defaults differ from TrainOptions' (the library makes no noisy copy).
train::TrainOptions cli_defaults() {
  train::TrainOptions o;
  // 1.5x eval's --noise-mm default (the robot's documented sensor noise), as margin: trained at
  // exactly 1 mm the model fell behind constant velocity at 2 mm; at 1.5 mm it stays ahead for
  // 12 % of clean accuracy (measured in docs/results.md).
  o.input_noise_mm = 1.5;
  return o;
}

struct Args {
  std::vector<train::SourceSpec> sources;
  train::ScalerFit scaler = train::ScalerFit::weighted;
  std::string out, history, report_json;
  long split_seed = 1;
  train::TrainOptions opt = cli_defaults();
  bool paper = false;
  std::vector<std::string> given;  // the valued flags on the command line
};

// The flags whose setting --paper fixes itself.
constexpr const char* kPaperFixes[] = {"--method",         "--init",       "--input-noise-mm",
                                       "--noisy-fraction", "--depth",      "--min-stage-batches",
                                       "--accel-weight",   "--checkpoint", "--resume"};

bool given(const Args& a, const char* flag) {
  return std::find(a.given.begin(), a.given.end(), flag) != a.given.end();
}

// After all flags: --paper's settings, and the checks that depend on it. 0 or 2 (reported).
int finish_paper(Args& a) {
  const long stage = a.opt.max_stage;
  if (!a.paper) {
    if (given(a, "--cache-stride")) {
      std::fprintf(stderr, "tandem-lab train: --cache-stride applies only with --paper\n");
      return 2;
    }
    if (stage > est::kHorizon) {
      std::fprintf(stderr,
                   "tandem-lab train: --max-stage expects an integer in [0, %d] (up to %d "
                   "with --paper), got '%ld'\n",
                   est::kHorizon, train::kPaperMaxStage, stage);
      return 2;
    }
    return 0;
  }
  for (const char* f : kPaperFixes) {
    if (given(a, f)) {
      std::fprintf(stderr,
                   "tandem-lab train: --paper sets what %s would (the paper's procedure); "
                   "drop %s\n",
                   f, f);
      return 2;
    }
  }
  if (a.opt.freeze_linear || a.opt.resume_from_best) {
    std::fprintf(stderr, "tandem-lab train: --paper starts from random weights: drop %s\n",
                 a.opt.freeze_linear ? "--freeze-linear" : "--from-best");
    return 2;
  }
  a.opt = train::paper_options(a.opt);
  if (given(a, "--max-stage")) a.opt.max_stage = static_cast<int>(stage);
  if (a.report_json.empty()) {
    a.report_json = std::filesystem::path(a.out).replace_extension(".train.json").string();
  }
  return 0;
}

// 0 = ok, 2 = usage error (already reported).
int parse(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const char* f = argv[i];
    if (std::strcmp(f, "--quiet") == 0) {
      a.opt.progress = false;
      continue;
    }
    if (std::strcmp(f, "--freeze-linear") == 0) {
      a.opt.freeze_linear = true;
      continue;
    }
    if (std::strcmp(f, "--from-best") == 0) {
      a.opt.resume_from_best = true;
      continue;
    }
    if (std::strcmp(f, "--paper") == 0) {
      a.paper = true;
      continue;
    }
    if (std::strcmp(f, "--train-only") == 0) {
      if (a.sources.empty()) {
        std::fprintf(stderr, "tandem-lab train: --train-only applies to the --data before it; none given yet\n");
        return 2;
      }
      a.sources.back().train_only = true;
      continue;
    }
    if (std::strcmp(f, "--help") == 0 || std::strcmp(f, "-h") == 0) {
      std::fputs(kUsage, stdout);
      std::exit(0);
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "tandem-lab train: %s needs a value\n%s", f, kUsage);
      return 2;
    }
    const char* v = argv[++i];
    a.given.emplace_back(f);
    long n = 0;
    bool ok = true;
    std::string err;
    if (std::strcmp(f, "--data") == 0) {
      train::SourceSpec src;
      ok = train::parse_source("--data", v, src, err);
      if (ok) a.sources.push_back(src);
    } else if (std::strcmp(f, "--exclude-dyads") == 0) {
      if (a.sources.empty()) {
        ok = false;
        err = "--exclude-dyads applies to the --data before it; none given yet";
      } else {
        ok = train::parse_dyad_list(f, v, a.sources.back().exclude_dyads, err);
      }
    } else if (std::strcmp(f, "--scaler") == 0) {
      if (std::strcmp(v, "weighted") == 0) a.scaler = train::ScalerFit::weighted;
      else if (std::strcmp(v, "first") == 0) a.scaler = train::ScalerFit::first;
      else ok = (err = std::string("--scaler expects weighted or first, got '") + v + "'", false);
    } else if (std::strcmp(f, "--out") == 0) {
      a.out = v;
    } else if (std::strcmp(f, "--history") == 0) {
      a.history = v;
    } else if (std::strcmp(f, "--report-json") == 0) {
      a.report_json = v;
    } else if (std::strcmp(f, "--cache-stride") == 0) {
      ok = parse_long(f, v, 1, 1L << 30, n);
      a.opt.paper_cache_stride = static_cast<int>(n);
    } else if (std::strcmp(f, "--checkpoint") == 0) {
      a.opt.checkpoint_path = v;
    } else if (std::strcmp(f, "--resume") == 0) {
      a.opt.resume_path = v;
    } else if (std::strcmp(f, "--method") == 0) {
      if (std::strcmp(v, "engel") == 0) a.opt.method = train::Method::engel;
      else if (std::strcmp(v, "rollout") == 0) a.opt.method = train::Method::rollout;
      else ok = (std::fprintf(stderr, "tandem-lab train: --method expects engel or rollout, got '%s'\n", v), false);
    } else if (std::strcmp(f, "--activation") == 0) {
      if (std::strcmp(v, "relu") == 0) a.opt.activation = est::Activation::relu;
      else if (std::strcmp(v, "tanh") == 0) a.opt.activation = est::Activation::tanh;
      else ok = (std::fprintf(stderr, "tandem-lab train: --activation expects relu or tanh, got '%s'\n", v), false);
    } else if (std::strcmp(f, "--init") == 0) {
      if (std::strcmp(v, "linear") == 0) a.opt.init = train::Init::linear;
      else if (std::strcmp(v, "random") == 0) a.opt.init = train::Init::random;
      else if (std::strcmp(v, "persistence") == 0) a.opt.init = train::Init::persistence;
      else if (std::strcmp(v, "const-accel") == 0) a.opt.init = train::Init::const_accel;
      else ok = (std::fprintf(stderr, "tandem-lab train: --init expects linear, persistence, const-accel or random, got '%s'\n", v), false);
    } else if (std::strcmp(f, "--input-noise-mm") == 0) {
      ok = parse_double(f, v, 0.0, 100.0, a.opt.input_noise_mm);
    } else if (std::strcmp(f, "--noisy-fraction") == 0) {
      ok = parse_double(f, v, 0.0, 1.0, a.opt.noisy_fraction);
    } else if (std::strcmp(f, "--depth") == 0) {
      if (std::strcmp(v, "upto") == 0) a.opt.depth_up_to_k = true;
      else if (std::strcmp(v, "exact") == 0) a.opt.depth_up_to_k = false;
      else ok = (std::fprintf(stderr, "tandem-lab train: --depth expects upto or exact, got '%s'\n", v), false);
    } else if (std::strcmp(f, "--seed") == 0) {
      ok = parse_long(f, v, 0, 1L << 62, n);
      a.opt.seed = static_cast<std::uint64_t>(n);
    } else if (std::strcmp(f, "--split-seed") == 0) {
      ok = parse_long(f, v, 0, 1L << 62, a.split_seed);
    } else if (std::strcmp(f, "--threshold") == 0) {
      ok = parse_double(f, v, 1e-9, 1e3, a.opt.threshold);
    } else if (std::strcmp(f, "--consecutive") == 0) {
      ok = parse_long(f, v, 1, 1000, n);
      a.opt.consecutive = static_cast<int>(n);
    } else if (std::strcmp(f, "--max-minutes") == 0) {
      ok = parse_double(f, v, 0.0, 1e5, a.opt.max_minutes);
    } else if (std::strcmp(f, "--max-batches") == 0) {
      ok = parse_long(f, v, 0, 1L << 40, a.opt.max_batches);
    } else if (std::strcmp(f, "--stage-batches") == 0) {
      ok = parse_long(f, v, 0, 1L << 40, a.opt.stage_batches);
    } else if (std::strcmp(f, "--min-stage-batches") == 0) {
      ok = parse_long(f, v, 0, 1L << 40, a.opt.min_stage_batches);
    } else if (std::strcmp(f, "--max-stage") == 0) {
      // Checked against 50 once it is known whether --paper was given (finish_paper).
      ok = parse_long(f, v, 0, train::kPaperMaxStage, n);
      a.opt.max_stage = static_cast<int>(n);
    } else if (std::strcmp(f, "--mix") == 0) {
      ok = parse_double(f, v, 0.0, 1.0, a.opt.mix);
    } else if (std::strcmp(f, "--rollout-steps") == 0) {
      ok = parse_long(f, v, 1, est::kMaxHorizon, n);
      a.opt.rollout_steps = static_cast<int>(n);
    } else if (std::strcmp(f, "--rollout-batches") == 0) {
      ok = parse_long(f, v, 0, 1L << 40, a.opt.rollout_batches);
    } else if (std::strcmp(f, "--accel-weight") == 0) {
      ok = parse_double(f, v, 0.0, 1e3, a.opt.accel_weight);
    } else if (std::strcmp(f, "--eval-every") == 0) {
      ok = parse_long(f, v, 1, 1L << 40, n);
      a.opt.eval_every_batches = static_cast<int>(n);
    } else if (std::strcmp(f, "--lr") == 0) {
      ok = parse_double(f, v, 1e-9, 1.0, a.opt.learning_rate);
    } else if (std::strcmp(f, "--batch") == 0) {
      ok = parse_long(f, v, 2, 1 << 16, n);
      a.opt.batch = static_cast<int>(n);
    } else if (std::strcmp(f, "--threads") == 0) {
      ok = parse_long(f, v, 1, 64, n);
      a.opt.threads = static_cast<int>(n);
    } else {
      std::fprintf(stderr, "tandem-lab train: unknown option '%s'\n%s", f, kUsage);
      return 2;
    }
    if (!ok) {
      if (!err.empty()) std::fprintf(stderr, "tandem-lab train: %s\n", err.c_str());
      return 2;
    }
  }
  if (a.sources.empty() || a.out.empty()) {
    std::fprintf(stderr, "tandem-lab train: --data and --out are required\n%s", kUsage);
    return 2;
  }
  return finish_paper(a);
}

// Evenly spaced whole training windows in SI units: they set the fixed-point ranges.
std::vector<float> calibration_windows(const train::TrainData& d, int count) {
  std::vector<float> out;
  std::size_t total = 0;
  for (const auto& t : d.train) total += t.size() >= est::kWindow ? t.size() - est::kWindow + 1 : 0;
  if (total == 0) return out;
  const std::size_t stride = std::max<std::size_t>(1, total / static_cast<std::size_t>(count));
  std::size_t k = 0;
  for (const auto& t : d.train) {
    if (t.size() < est::kWindow) continue;
    for (std::size_t s = 0; s + est::kWindow <= t.size(); ++s, ++k) {
      if (k % stride != 0) continue;
      for (std::size_t p = 0; p < est::kWindow; ++p) out.insert(out.end(), t[s + p].begin(), t[s + p].end());
    }
  }
  return out;
}

// Why the engel stages ended, in words (also the report's "end").
std::string end_of_training(const train::TrainReport& r, const train::TrainOptions& o) {
  if (r.stopped_by_batches) {
    return "stopped by the batch budget (--max-batches " + std::to_string(o.max_batches) +
           ") in stage " + std::to_string(r.stages.empty() ? 0 : r.stages.back().stage);
  }
  if (r.stopped_by_time) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", o.max_minutes);
    return std::string("stopped by time (--max-minutes ") + buf + ") in stage " +
           std::to_string(r.stages.empty() ? 0 : r.stages.back().stage);
  }
  if (r.failed_stage >= 0) {
    return "stage " + std::to_string(r.failed_stage) + " did not converge within " +
           std::to_string(o.stage_batches) + " batches";
  }
  if (r.reached_max_stage) {
    return "every stage up to --max-stage " + std::to_string(o.max_stage) + " converged";
  }
  return "";
}

void json_array(std::ostream& f, const std::vector<double>& v) {
  f << '[';
  for (std::size_t i = 0; i < v.size(); ++i) f << (i == 0 ? "" : ",") << v[i];
  f << ']';
}

void json_flatness(std::ostream& f, const std::vector<double>& mse_by_h) {
  const train::Flatness x = train::flatness(mse_by_h);
  f << "{\"max_over_min\":" << x.max_over_min << ",\"h50_over_h1\":" << x.last_over_first
    << ",\"loglog_slope\":" << x.loglog_slope << '}';
}

void json_metric(std::ostream& f, const train::HorizonMetric& m) {
  f << "{\"mlp_mse\":" << m.mlp_mse << ",\"const_vel_mse\":" << m.const_vel_mse
    << ",\"ratio\":" << m.mlp_mse / m.const_vel_mse << ",\"mlp_by_h\":";
  json_array(f, m.mlp_by_h);
  f << ",\"const_vel_by_h\":";
  json_array(f, m.const_vel_by_h);
  f << ",\"flatness\":{\"mlp\":";
  json_flatness(f, m.mlp_by_h);
  f << ",\"const_vel\":";
  json_flatness(f, m.const_vel_by_h);
  f << "}}";
}

bool write_report_json(const std::string& path, const Args& a, const train::TrainReport& r) {
  std::ofstream f(path);
  if (!f) return false;
  const train::TrainOptions& o = a.opt;
  f << std::setprecision(9) << "{\"procedure\":\"" << (o.paper ? "paper" : "shipped")
    << "\",\"model\":\"" << a.out << "\",\"seed\":" << o.seed << ",\"lr\":" << o.learning_rate
    << ",\"loss\":\"" << (o.loss == train::Loss::sum ? "sum" : "mean")
    << "\",\"threshold\":" << o.threshold << ",\"consecutive\":" << o.consecutive
    << ",\"stage_batches\":" << o.stage_batches << ",\"min_stage_batches\":" << o.min_stage_batches
    << ",\"max_stage\":" << o.max_stage << ",\"mix\":" << o.mix
    << ",\"cache_stride\":" << (o.paper ? o.paper_cache_stride : 0)
    << ",\"max_minutes\":" << o.max_minutes << ",\"max_batches\":" << o.max_batches << ",\n"
    << "\"one_step_converged\":" << (r.one_step_converged ? "true" : "false")
    << ",\"stages_converged\":" << r.stages_converged << ",\"failed_stage\":";
  if (r.failed_stage >= 0) {
    f << r.failed_stage;
  } else {
    f << "null";
  }
  f << ",\"stopped_by_time\":" << (r.stopped_by_time ? "true" : "false")
    << ",\"stopped_by_batches\":" << (r.stopped_by_batches ? "true" : "false")
    << ",\"reached_max_stage\":" << (r.reached_max_stage ? "true" : "false") << ",\"end\":\""
    << end_of_training(r, o) << "\",\"batches\":" << r.batches << ",\"seconds\":" << r.seconds
    << ",\"eval_windows\":" << o.eval_windows << ",\n\"val\":";
  json_metric(f, r.val);
  f << ",\n\"train\":";
  json_metric(f, r.train);
  f << ",\n\"stages\":[";
  for (std::size_t i = 0; i < r.stages.size(); ++i) {
    const train::StageRecord& s = r.stages[i];
    f << (i == 0 ? "\n" : ",\n") << "{\"stage\":" << s.stage << ",\"batches\":" << s.batches
      << ",\"seconds\":" << s.seconds << ",\"converged\":" << (s.converged ? "true" : "false")
      << ",\"cache_builds\":" << s.cache_builds << ",\"cache_windows\":" << s.cache_windows
      << ",\"predicted_steps\":" << s.predicted_steps << ",\"cache_seconds\":" << s.cache_seconds
      << ",\"val_mlp_mse\":" << s.val_mlp_mse << '}';
  }
  f << "]}\n";
  return static_cast<bool>(f);
}

bool write_history(const std::string& path, const train::TrainReport& r) {
  std::ofstream f(path);
  if (!f) return false;
  f << "batch,stage,train_loss,val_loss\n";
  for (const auto& p : r.history) f << p.batch << ',' << p.stage << ',' << p.train_loss << ',' << p.val_loss << '\n';
  return static_cast<bool>(f);
}

int run_train(int argc, char** argv) {
  Args a;
  if (const int rc = parse(argc, argv, a); rc != 0) return rc;
  train::TrainData td;
  try {
    for (std::size_t k = 0; k < a.sources.size(); ++k) {
      const train::SourceSpec& src = a.sources[k];
      if (!std::filesystem::is_directory(src.dir)) {
        std::fprintf(stderr, "tandem-lab train: --data '%s': not a directory\n", src.dir.c_str());
        return 2;
      }
      const data::Dataset ds = data::load_dataset(src.dir);
      train::SourceSplit split;
      std::string err;
      if (!train::split_source(ds, src, static_cast<std::uint64_t>(a.split_seed), 0.75, split, err)) {
        std::fprintf(stderr, "tandem-lab train: %s\n", err.c_str());
        return 2;
      }
      train::add_source(ds, split, static_cast<int>(k), a.opt.input_noise_mm, a.opt.seed, td);
      std::fprintf(stderr,
                   "tandem-lab train: %s (weight %g%s): %zu trials (%d bad dropped), %zu samples; "
                   "%zu train dyads, %zu validation dyads, %zu excluded\n",
                   src.dir.c_str(), src.weight, src.train_only ? ", train-only" : "", ds.trials.size(),
                   ds.dropped_bad, ds.total_samples(), split.train_dyads.size(),
                   split.val_dyads.size(), src.exclude_dyads.size());
    }
    train::set_shares(a.sources, td);
    td.scaler = train::fit_weighted_scaler(td, a.scaler);
    if (td.val.empty()) {
      std::fprintf(stderr, "tandem-lab train: every --data source is --train-only or held out: "
                           "nothing left to validate on\n");
      return 2;
    }
    if (a.sources.size() == 1) {
      // One source samples uniformly as before (the shipped model reproduces bit for bit).
      td.source_share.clear();
      td.train_source.clear();
      td.val_source.clear();
    }
    a.opt.data_setup = train::describe_sources(a.sources, static_cast<std::uint64_t>(a.split_seed), a.scaler);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tandem-lab train: %s\n", e.what());
    return 1;
  }
  est::MlpWeights w;
  train::TrainReport r;
  std::string err;
  if (!train::train_mlp(td, a.opt, w, r, err)) {
    std::fprintf(stderr, "tandem-lab train: %s\n", err.c_str());
    return 1;
  }
  const std::vector<float> calib = calibration_windows(td, 512);
  est::ModelFile m{w, est::quantize(w, calib)};
  if (const std::string bad = est::validate_model(m); !bad.empty()) {
    std::fprintf(stderr, "tandem-lab train: %s: trained model is not valid: %s\n", a.out.c_str(),
                 bad.c_str());
    return 1;
  }
  if (const std::string e = est::save_model(a.out, m); !e.empty()) {
    std::fprintf(stderr, "tandem-lab train: %s\n", e.c_str());
    return 1;
  }
  if (!a.history.empty() && !write_history(a.history, r)) {
    std::fprintf(stderr, "tandem-lab train: %s: cannot write the loss history\n", a.history.c_str());
    return 1;
  }
  std::printf(
      "method=%s batches=%ld seconds=%.1f one_step_converged=%d stages_converged=%d "
      "stopped_by_time=%d\n"
      "val   h1-50 mse: mlp=%.6f const_vel=%.6f ratio=%.3f (m/s)^2, %d fixed windows\n"
      "train h1-50 mse: mlp=%.6f const_vel=%.6f gap=%.1f%%\nwrote %s\n",
      a.opt.method == train::Method::engel ? "engel" : "rollout", r.batches, r.seconds,
      r.one_step_converged ? 1 : 0, r.stages_converged, r.stopped_by_time ? 1 : 0, r.val.mlp_mse,
      r.val.const_vel_mse, r.val.mlp_mse / r.val.const_vel_mse, a.opt.eval_windows,
      r.train.mlp_mse, r.train.const_vel_mse,
      100.0 * (r.val.mlp_mse - r.train.mlp_mse) / r.train.mlp_mse, a.out.c_str());
  if (a.paper) {
    const train::Flatness fm = train::flatness(r.val.mlp_by_h);
    const train::Flatness fc = train::flatness(r.val.const_vel_by_h);
    std::printf(
        "paper: %s; stages_converged=%d\n"
        "paper: val MSE(h) over h1-50: mlp max/min=%.2f h50/h1=%.2f slope(log-log)=%.2f; "
        "const_vel max/min=%.2f h50/h1=%.2f slope=%.2f\n",
        end_of_training(r, a.opt).c_str(), r.stages_converged, fm.max_over_min, fm.last_over_first,
        fm.loglog_slope, fc.max_over_min, fc.last_over_first, fc.loglog_slope);
  }
  if (!a.report_json.empty()) {
    if (!write_report_json(a.report_json, a, r)) {
      std::fprintf(stderr, "tandem-lab train: %s: cannot write the report (--report-json)\n",
                   a.report_json.c_str());
      return 1;
    }
    std::printf("wrote %s\n", a.report_json.c_str());
  }
  return 0;
}

#else

int run_train(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::fputs(kUsage, stdout);
      break;
    }
  }
  std::fprintf(stderr,
               "tandem-lab train: this tandem-lab was built without libtorch (install "
               "libtorch-dev and configure with -DTANDEM_WITH_TORCH=ON)\n");
  return 2;
}

#endif

const Registrar kTrain{{"train", "train the intent MLP with libtorch (engel | rollout)", &run_train}};

}  // namespace
}  // namespace tandem::lab
