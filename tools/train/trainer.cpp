#include "tools/train/trainer.hpp"

#include <dlfcn.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "tools/train/checkpoint.hpp"
#include "tools/train/linear_init.hpp"
#include "tools/train/net.hpp"
#include "tools/train/paper.hpp"
#include "tools/train/windows.hpp"

namespace tandem::train {
namespace {

using Clock = std::chrono::steady_clock;

// Debian's libtorch calls whatever libblas.so.3 is; when that is OpenBLAS its own thread pool
// must be pinned too, or the thread count (and with it the summation order) drifts.
void pin_threads(int threads) {
  // Every torch op that makes a new tensor allocates; blocks of a few hundred KB are above
  // glibc's mmap threshold, and mmap + page faults made one Adam step 7 ms instead of 0.7 ms
  // here. Keeping freed memory in the heap makes the allocations reuse it.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 64 << 20);
  at::set_num_threads(threads);
  using SetFn = void (*)(int);
  if (void* f = dlsym(RTLD_DEFAULT, "openblas_set_num_threads")) {
    reinterpret_cast<SetFn>(f)(threads);
  }
}

// A window set's metric windows with enough future for the metric's horizon.
HorizonMetric metric_on(Net& net, const WindowSet& set, const torch::Tensor& starts,
                        const est::Scaler& scaler) {
  torch::NoGradGuard ng;
  const bool was_training = net->is_training();
  net->eval();
  auto vstd = torch::tensor({scaler.std[0], scaler.std[1], scaler.std[2]});
  double mlp_sum = 0.0;
  double cv_sum = 0.0;
  std::vector<double> mlp_h(est::kHorizon, 0.0), cv_h(est::kHorizon, 0.0);
  long count = 0;
  constexpr long kChunk = 256;
  for (long s0 = 0; s0 < starts.size(0); s0 += kChunk) {
    const long n = std::min(kChunk, starts.size(0) - s0);
    auto seq = set.gather(starts.narrow(0, s0, n));
    auto window = seq.narrow(1, 0, est::kWindow);
    auto last_v = window.select(1, est::kWindow - 1).narrow(1, 0, 3);
    for (int h = 0; h < est::kHorizon; ++h) {
      auto pred = predict_next(net, window);
      auto truth_v = seq.select(1, est::kWindow + h).narrow(1, 0, 3);
      auto e = (pred.narrow(1, 0, 3) - truth_v) * vstd;
      auto c = (last_v - truth_v) * vstd;
      const double e2 = e.pow(2).sum().item<double>();
      const double c2 = c.pow(2).sum().item<double>();
      mlp_sum += e2;
      cv_sum += c2;
      mlp_h[static_cast<std::size_t>(h)] += e2;
      cv_h[static_cast<std::size_t>(h)] += c2;
      window = shift_in(window, pred);
    }
    count += n;
  }
  if (was_training) net->train();
  const double denom = static_cast<double>(count) * est::kHorizon * 3.0;
  for (int h = 0; h < est::kHorizon; ++h) {
    mlp_h[static_cast<std::size_t>(h)] /= static_cast<double>(count) * 3.0;
    cv_h[static_cast<std::size_t>(h)] /= static_cast<double>(count) * 3.0;
  }
  return HorizonMetric{mlp_sum / denom, cv_sum / denom, mlp_h, cv_h};
}

// Stage k: the first round(mix * B) windows get their newest d samples replaced by the
// network's own predictions (d = k, or uniform in 1..k), fed in one step at a time exactly as
// the runtime iterates; the rest stay measured. Stage 0 is plain one-step prediction. Windows
// and the measured samples shifted in come from `seq.input` (what the robot's sensors give),
// targets from `seq.target`.
Batch engel_batch(Net& net, const Seqs& seq, int k, double mix, bool up_to_k, at::Generator& gen) {
  const auto& in = seq.input;
  const long b = in.size(0);
  auto window = in.narrow(1, 0, est::kWindow);
  const long n_iter = k == 0 ? 0 : std::lround(mix * static_cast<double>(b));
  if (n_iter > 0) {
    torch::NoGradGuard ng;
    auto depth = up_to_k ? torch::randint(1, k + 1, {n_iter}, gen, torch::kInt64)
                         : torch::full({n_iter}, k, torch::kInt64);
    auto w = window.narrow(0, 0, n_iter);
    for (int t = 0; t < k; ++t) {
      auto pred = predict_next(net, w);
      auto truth = in.narrow(0, 0, n_iter).select(1, est::kWindow + t);
      auto use_pred = (depth >= (k - t)).unsqueeze(1);
      w = shift_in(w, torch::where(use_pred, pred, truth));
    }
    // The measured rows must see the same span of time (their targets are k steps later too),
    // so every row's window ends k samples further on.
    auto rest = in.narrow(0, n_iter, b - n_iter).narrow(1, k, est::kWindow);
    window = torch::cat({w, rest}, 0);
  } else if (k > 0) {
    window = in.narrow(1, k, est::kWindow);
  }
  return Batch{window.reshape({b, -1}), seq.target.select(1, est::kWindow + k)};
}

// Mean squared error with per-channel weights [6] (normalised so equal weights = plain MSE).
torch::Tensor weighted_mse(const torch::Tensor& pred, const torch::Tensor& target,
                           const torch::Tensor& channel_w) {
  return ((pred - target).pow(2) * channel_w).mean();
}

torch::Tensor rollout_loss(Net& net, const Seqs& seq, int steps, const torch::Tensor& channel_w) {
  auto window = seq.input.narrow(1, 0, est::kWindow);
  torch::Tensor loss = torch::zeros({});
  for (int t = 0; t < steps; ++t) {
    auto pred = predict_next(net, window);
    loss = loss + weighted_mse(pred, seq.target.select(1, est::kWindow + t), channel_w);
    window = shift_in(window, pred);
  }
  return loss / static_cast<double>(steps);
}

std::string fmt_time(double s) {
  char buf[32];
  const long t = std::lround(std::max(0.0, s));
  std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  return buf;
}

class Run {
 public:
  Run(const TrainData& data, const TrainOptions& o) : data_(data), o_(o) {}

  bool start(std::string& error) {
    if (o_.batch < 2 || o_.consecutive < 1 || o_.max_stage < 0 ||
        o_.max_stage > (o_.paper ? kPaperMaxStage : est::kHorizon) || o_.rollout_steps < 1 ||
        o_.threshold <= 0.0 || o_.mix < 0.0 || o_.mix > 1.0 || !(o_.accel_weight >= 0.0) ||
        o_.eval_every_batches < 1) {
      error = "train options: need batch >= 2, consecutive >= 1, 0 <= max_stage <= 50 (" +
              std::to_string(kPaperMaxStage) +
              " with paper), "
              "rollout_steps >= 1, threshold > 0, 0 <= mix <= 1, accel_weight >= 0, "
              "eval_every_batches >= 1";
      return false;
    }
    if (o_.paper && (o_.method != Method::engel || o_.paper_cache_stride < 1 ||
                     !o_.checkpoint_path.empty() || !o_.resume_path.empty())) {
      // A resume would rebuild the stage's cache from other weights than the stage began with.
      error =
          "train options: paper needs method engel, paper_cache_stride >= 1 and no "
          "checkpoint or resume (the per-stage prediction cache is not checkpointed)";
      return false;
    }
    if (!(o_.noisy_fraction >= 0.0 && o_.noisy_fraction <= 1.0) || o_.linear_stride < 1 ||
        !(o_.linear_ridge > 0.0)) {
      error = "train options: need 0 <= noisy_fraction <= 1, linear_stride >= 1, linear_ridge > 0";
      return false;
    }
    if (o_.init == Init::linear && o_.activation != est::Activation::relu) {
      error = "train options: init linear needs relu (tanh carriers are only linear near 0); "
              "with tanh use init persistence";
      return false;
    }
    if (o_.freeze_linear && o_.init == Init::random) {
      error = "train options: freeze-linear needs a carrier start (linear, persistence or "
              "const-accel); with init random there is nothing to keep";
      return false;
    }
    pin_threads(std::max(1, o_.threads));
    torch::manual_seed(o_.seed);
    gen_ = at::detail::createCPUGenerator(o_.seed ^ 0x9e3779b97f4a7c15ULL);
    const int future = std::max(est::kHorizon, o_.method == Method::rollout ? o_.rollout_steps
                                                                           : o_.max_stage) + 1;
    if (!train_w_.build(data_.train, data_.scaler, future, "training", error, &data_.train_noisy) ||
        !val_w_.build(data_.val, data_.scaler, future, "validation", error)) {
      if (o_.paper && o_.max_stage > est::kHorizon) {
        error += " (max_stage " + std::to_string(o_.max_stage) + " needs trials of at least " +
                 std::to_string(est::kWindow + future) + " samples; lower it)";
      }
      return false;
    }
    const bool multi = data_.source_share.size() > 1;
    if (multi && (!train_w_.set_sources(data_.train_source, data_.source_share, true, "training", error) ||
                  !val_w_.set_sources(data_.val_source, data_.source_share, false, "validation", error))) {
      return false;
    }
    metric_val_ = val_w_.fixed_starts(o_.eval_windows, o_.seed + 1);
    metric_train_ = train_w_.fixed_starts(o_.eval_windows, o_.seed + 2);
    if (o_.paper) {
      paper_train_starts_ = train_w_.strided_starts(o_.paper_cache_stride);
      paper_val_starts_ = val_w_.strided_starts(o_.paper_cache_stride);
    }
    net_ = Net(o_.activation);
    LinearOneStep linear;
    if (o_.init == Init::linear && o_.resume_path.empty()) {
      // The noisy copy enters the fit as a second pass over the same windows (share 1/2).
      const std::vector<double> row_w =
          multi ? row_weights_by_share(data_.train, data_.train_source, data_.source_share, o_.linear_stride)
                : std::vector<double>{};
      if (!fit_linear_one_step(data_.train, data_.train_noisy, data_.scaler, o_.linear_stride,
                               o_.linear_ridge, linear, error, row_w)) {
        return false;
      }
    }
    init_carriers(net_, o_.init, data_.scaler, &linear);
    const double aw = o_.accel_weight;
    const double norm = 6.0 / (3.0 + 3.0 * aw);
    channel_w_ = torch::tensor({norm, norm, norm, aw * norm, aw * norm, aw * norm}, torch::kFloat32);
    adam_ = std::make_unique<torch::optim::Adam>(
        net_->parameters(), torch::optim::AdamOptions(o_.learning_rate));
    export_weights(net_, data_.scaler, best_);
    if (!o_.resume_path.empty()) {
      CheckpointState st;
      if (!load_checkpoint(o_.resume_path, o_, net_, *adam_, gen_, st, best_, error)) {
        return false;
      }
      s_ = st;
      if (o_.resume_from_best) {
        if (!import_weights(best_, net_, error)) return false;
        for (auto& g : adam_->param_groups()) {
          static_cast<torch::optim::AdamOptions&>(g.options()).lr(o_.learning_rate);
        }
      }
    } else {
      consider_best();  // the starting point (e.g. persistence) is a candidate too
    }
    return true;
  }

  bool run(TrainReport& report, std::string& error) {
    t0_ = Clock::now();
    last_ckpt_ = t0_;
    const bool ok = o_.method == Method::engel ? run_engel(error) : run_rollout(error);
    if (!ok) return false;
    if (!o_.checkpoint_path.empty() && !save(error)) return false;
    if (o_.progress) std::fprintf(stderr, "\n");
    Net best_net(o_.activation);
    if (!import_weights(best_, best_net, error)) return false;
    report.val = metric_on(best_net, val_w_, metric_val_, data_.scaler);
    report.train = metric_on(best_net, train_w_, metric_train_, data_.scaler);
    report.stages_converged = s_.stages_converged;
    report.one_step_converged = s_.one_step_converged;
    report.stopped_by_time = stopped_by_time_;
    report.stopped_by_batches = stopped_by_batches_;
    report.failed_stage = failed_stage_;
    report.reached_max_stage = o_.method == Method::engel && reached_max_stage_;
    report.stages = stages_;
    report.batches = s_.total_batches;
    report.seconds = elapsed();
    report.history = s_.history;
    return true;
  }

  const est::MlpWeights& best() const { return best_; }

 private:
  double elapsed() const {
    return s_.elapsed_s + std::chrono::duration<double>(Clock::now() - t0_).count();
  }
  // Either budget ends the run the same way (best weights kept, the stage not counted as failed).
  bool out_of_time() {
    if (o_.max_batches > 0 && s_.total_batches >= o_.max_batches) {
      stopped_by_batches_ = true;
      stopped_by_time_ = true;
    }
    if (elapsed() >= o_.max_minutes * 60.0) stopped_by_time_ = true;
    return stopped_by_time_;
  }

  // One Adam step plus the matching validation batch; returns the validation loss.
  double step(const Seqs& train_seq, const Seqs& val_seq, int k) {
    double train_loss = 0.0;
    double val_loss = 0.0;
    if (o_.method == Method::rollout && k > 0) {
      auto loss = rollout_loss(net_, train_seq, o_.rollout_steps, channel_w_);
      adam_->zero_grad();
      loss.backward();
      freeze_carriers();
      adam_->step();
      train_loss = loss.item<double>();
      torch::NoGradGuard ng;
      val_loss = rollout_loss(net_, val_seq, o_.rollout_steps, channel_w_).item<double>();
    } else {
      const bool cached = o_.paper && k > 0;
      auto b = cached ? paper_batch(train_w_, train_cache_, o_.batch, o_.mix, gen_)
                      : engel_batch(net_, train_seq, k, o_.mix, o_.depth_up_to_k, gen_);
      auto loss = batch_loss(net_->forward(b.input), b.target, channel_w_, o_.loss);
      adam_->zero_grad();
      loss.backward();
      freeze_carriers();
      adam_->step();
      // Reported (and so the history) as the mean either way, comparable across losses.
      train_loss = loss.item<double>() /
                   (o_.loss == Loss::sum ? static_cast<double>(b.target.numel()) : 1.0);
      torch::NoGradGuard ng;
      // The threshold rule always sees the validation batch's mean, so --threshold means the
      // same with either loss.
      auto v = cached ? paper_batch(val_w_, val_cache_, o_.batch, o_.mix, gen_)
                      : engel_batch(net_, val_seq, k, o_.mix, o_.depth_up_to_k, gen_);
      val_loss = weighted_mse(net_->forward(v.input), v.target, channel_w_).item<double>();
    }
    last_train_ = train_loss;
    last_val_ = val_loss;
    if (s_.total_batches % 100 == 0) {
      s_.history.push_back(LossPoint{s_.total_batches, k, train_loss, val_loss});
    }
    ++s_.total_batches;
    ++s_.stage_batches;
    return val_loss;
  }

  // freeze_linear: the carrier path keeps its weights; the other units learn what it misses.
  void freeze_carriers() {
    if (!o_.freeze_linear) return;
    torch::NoGradGuard ng;
    for (torch::nn::Linear* l : {&net_->l0, &net_->l1, &net_->l2}) {
      (*l)->weight.grad().narrow(0, 0, kCarrierUnits).zero_();
      (*l)->bias.grad().narrow(0, 0, kCarrierUnits).zero_();
    }
    net_->l3->weight.grad().narrow(1, 0, kCarrierUnits).zero_();
  }

  void consider_best() {
    const HorizonMetric m = metric_on(net_, val_w_, metric_val_, data_.scaler);
    last_metric_ = m;
    if (m.mlp_mse < s_.best_metric) {
      s_.best_metric = m.mlp_mse;
      export_weights(net_, data_.scaler, best_);
    }
  }

  void progress(const char* phase, double eta_s) {
    if (!o_.progress) return;
    const auto now = Clock::now();
    if (now - last_print_ < std::chrono::seconds(1)) return;
    last_print_ = now;
    std::fprintf(stderr,
                 "\r[%s] stage %2d/%d batch %7ld loss %.5f val %.5f below %d/%d | h1-50 "
                 "mlp %.5f cv %.5f best %.5f | %s elapsed, ETA %s   ",
                 phase, s_.stage, o_.method == Method::engel ? o_.max_stage : 1,
                 s_.total_batches, last_train_, last_val_, s_.below, o_.consecutive,
                 last_metric_.mlp_mse, last_metric_.const_vel_mse,
                 std::isfinite(s_.best_metric) ? s_.best_metric : 0.0, fmt_time(elapsed()).c_str(),
                 fmt_time(eta_s).c_str());
    std::fflush(stderr);
  }

  bool maybe_checkpoint(std::string& error) {
    if (o_.checkpoint_path.empty()) return true;
    if (std::chrono::duration<double>(Clock::now() - last_ckpt_).count() < o_.checkpoint_every_s) {
      return true;
    }
    return save(error);
  }

  bool save(std::string& error) {
    last_ckpt_ = Clock::now();
    CheckpointState st = s_;
    st.elapsed_s = elapsed();
    return save_checkpoint(o_.checkpoint_path, o_, net_, *adam_, gen_, st, best_, error);
  }

  // Trains stage s_.stage until it converges; false = budget or time ran out.
  bool converge_stage(const char* phase, double& stage_time_s, std::string& error) {
    const auto t_stage = Clock::now();
    while (true) {
      if (out_of_time()) return false;
      if (s_.stage_batches >= o_.stage_batches) return false;
      // paper stages k >= 1 draw their batches from the stage's cache instead.
      const bool cached = o_.paper && s_.stage > 0;
      const Seqs tr = cached ? Seqs{} : train_w_.sample(o_.batch, gen_, o_.noisy_fraction);
      const Seqs va = cached ? Seqs{} : val_w_.sample(o_.batch, gen_);
      const double v = step(tr, va, s_.stage);
      if (!std::isfinite(v)) {
        error = "training diverged (validation loss not finite) at batch " +
                std::to_string(s_.total_batches) + "; try a smaller learning rate";
        return false;
      }
      s_.below = v < o_.threshold ? s_.below + 1 : 0;
      const double done_frac = static_cast<double>(s_.stage) / std::max(1, o_.max_stage);
      const double eta = done_frac > 0.0 ? elapsed() / done_frac * (1.0 - done_frac)
                                         : o_.max_minutes * 60.0 - elapsed();
      progress(phase, std::min(eta, o_.max_minutes * 60.0 - elapsed()));
      if (!maybe_checkpoint(error)) return false;
      if (s_.below >= o_.consecutive && s_.stage_batches >= o_.min_stage_batches) break;
    }
    stage_time_s = std::chrono::duration<double>(Clock::now() - t_stage).count();
    return true;
  }

  bool run_engel(std::string& error) {
    while (s_.stage <= o_.max_stage) {
      StageRecord rec;
      rec.stage = s_.stage;
      const auto t_stage = Clock::now();
      const int builds_before = cache_builds_;
      if (o_.paper && s_.stage > 0 && !out_of_time()) build_caches(rec);
      double t = 0.0;
      error.clear();
      rec.converged = converge_stage("engel", t, error);
      rec.batches = s_.stage_batches;
      rec.cache_builds = cache_builds_ - builds_before;
      rec.seconds = std::chrono::duration<double>(Clock::now() - t_stage).count();
      stages_.push_back(rec);
      if (!rec.converged) {
        if (!error.empty()) return false;
        if (!stopped_by_time_) failed_stage_ = s_.stage;
        break;  // a stage that does not converge in its budget ends the procedure
      }
      if (s_.stage == 0) {
        s_.one_step_converged = true;
      } else {
        s_.stages_converged = s_.stage;
      }
      if (o_.paper) {
        keep_stage();
      } else {
        consider_best();
      }
      stages_.back().val_mlp_mse = last_metric_.mlp_mse;
      ++s_.stage;
      s_.stage_batches = 0;
      s_.below = 0;
      if (!o_.checkpoint_path.empty() && !save(error)) return false;
    }
    reached_max_stage_ = s_.stage > o_.max_stage;
    // Nothing converged: what the procedure trained is all there is to return.
    if (o_.paper && !s_.one_step_converged) export_weights(net_, data_.scaler, best_);
    if (!std::isfinite(s_.best_metric)) consider_best();
    return true;
  }

  // paper: stage k's predictions, made once by the network as the stage begins.
  void build_caches(StageRecord& rec) {
    const auto t = Clock::now();
    train_cache_ = build_prediction_cache(net_, train_w_, paper_train_starts_, s_.stage);
    val_cache_ = build_prediction_cache(net_, val_w_, paper_val_starts_, s_.stage);
    ++cache_builds_;
    rec.cache_windows = train_cache_.starts.size(0);
    rec.predicted_steps = train_cache_.steps_rolled;
    rec.cache_seconds = std::chrono::duration<double>(Clock::now() - t).count();
  }

  // paper: the network at the end of every converged stage is the result (no pick by metric).
  void keep_stage() {
    last_metric_ = metric_on(net_, val_w_, metric_val_, data_.scaler);
    s_.best_metric = last_metric_.mlp_mse;
    export_weights(net_, data_.scaler, best_);
  }

  bool run_rollout(std::string& error) {
    if (s_.stage == 0) {
      double t = 0.0;
      error.clear();
      if (!converge_stage("1-step", t, error)) {
        if (!error.empty()) return false;
        consider_best();
        return true;
      }
      s_.one_step_converged = true;
      consider_best();
      s_.stage = 1;
      s_.stage_batches = 0;
    }
    const auto t_roll = Clock::now();
    const long at_start = s_.stage_batches;
    while (s_.stage_batches < o_.rollout_batches && !out_of_time()) {
      const Seqs tr = train_w_.sample(o_.batch, gen_, o_.noisy_fraction);
      const Seqs va = val_w_.sample(o_.batch, gen_);
      const double v = step(tr, va, 1);
      if (!std::isfinite(v)) {
        error = "rollout training diverged at batch " + std::to_string(s_.total_batches) +
                "; try a smaller learning rate";
        return false;
      }
      if (s_.stage_batches % o_.eval_every_batches == 0) consider_best();
      const double per = std::chrono::duration<double>(Clock::now() - t_roll).count() /
                         static_cast<double>(std::max(1L, s_.stage_batches - at_start));
      const double eta = per * static_cast<double>(o_.rollout_batches - s_.stage_batches);
      progress("rollout", std::min(eta, o_.max_minutes * 60.0 - elapsed()));
      if (!maybe_checkpoint(error)) return false;
    }
    consider_best();
    return true;
  }

  const TrainData& data_;
  TrainOptions o_;
  WindowSet train_w_, val_w_;
  torch::Tensor metric_val_, metric_train_;
  torch::Tensor channel_w_;
  Net net_{nullptr};
  std::unique_ptr<torch::optim::Adam> adam_;
  at::Generator gen_;
  est::MlpWeights best_;
  CheckpointState s_;
  HorizonMetric last_metric_{};
  double last_train_ = 0.0, last_val_ = 0.0;
  bool stopped_by_time_ = false;
  bool stopped_by_batches_ = false;
  // paper: stage starts strided over the sets, and the current stage's caches.
  torch::Tensor paper_train_starts_, paper_val_starts_;
  PredictionCache train_cache_, val_cache_;
  int cache_builds_ = 0;
  int failed_stage_ = -1;
  bool reached_max_stage_ = false;
  std::vector<StageRecord> stages_;
  Clock::time_point t0_{}, last_ckpt_{}, last_print_{};
};

}  // namespace

bool train_mlp(const TrainData& data, const TrainOptions& options, est::MlpWeights& out,
               TrainReport& report, std::string& error) {
  try {
    Run run(data, options);
    if (!run.start(error)) return false;
    if (!run.run(report, error)) return false;
    out = run.best();
    return true;
  } catch (const std::exception& e) {
    error = std::string("libtorch: ") + e.what();
    return false;
  }
}

bool horizon_metric(const std::vector<Series>& trials, const est::MlpWeights& weights,
                    int windows, std::uint64_t seed, HorizonMetric& out, std::string& error) {
  try {
    WindowSet set;
    if (!set.build(trials, weights.scaler, est::kHorizon + 1, "metric", error)) return false;
    Net net(weights.activation);
    if (!import_weights(weights, net, error)) return false;
    out = metric_on(net, set, set.fixed_starts(windows, seed), weights.scaler);
    return true;
  } catch (const std::exception& e) {
    error = std::string("libtorch: ") + e.what();
    return false;
  }
}

bool torch_forward(const est::MlpWeights& weights, const std::vector<float>& z_input,
                   std::vector<float>& z_output, std::string& error) {
  try {
    if (z_input.size() != static_cast<std::size_t>(est::kInputs)) {
      error = "torch_forward: input has " + std::to_string(z_input.size()) + " values, expected " +
              std::to_string(est::kInputs);
      return false;
    }
    Net net(weights.activation);
    if (!import_weights(weights, net, error)) return false;
    torch::NoGradGuard ng;
    auto x = torch::from_blob(const_cast<float*>(z_input.data()), {1, est::kInputs},
                              torch::kFloat32);
    auto y = net->forward(x).contiguous();
    z_output.assign(y.data_ptr<float>(), y.data_ptr<float>() + y.numel());
    return true;
  } catch (const std::exception& e) {
    error = std::string("libtorch: ") + e.what();
    return false;
  }
}

}  // namespace tandem::train
