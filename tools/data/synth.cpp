#include "tools/data/synth.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "hal/sim/rng.hpp"

namespace tandem::data {

SynthTrial synth_trial(const SynthOptions& o, int dyad, int task, int rep) {
  using sim::Rng;
  const auto key = static_cast<std::uint64_t>(dyad) * 10007ULL + static_cast<std::uint64_t>(task) * 101ULL +
                   static_cast<std::uint64_t>(rep);
  const std::uint64_t trial_seed = Rng::mix(o.seed, key);
  // Half of each dyad's trials with a blindfolded follower, alternating through task x rep.
  const auto follower = (task * o.reps + rep + dyad) % 2 == 0 ? sim::Follower::sighted
                                                              : sim::Follower::blindfolded;
  SynthTrial t;
  t.plan = sim::plan_trial(static_cast<sim::Task>(task), sim::sample_style(o.seed, dyad), follower,
                           trial_seed);

  Rng rng(Rng::mix(trial_seed, 0x5E45'0001ULL));
  const double sigma = rng.uniform(o.noise_min_m, o.noise_max_m);
  const double occlusion_rate = o.occlusion_per_s * (rng.chance(o.poor_tracking_prob) ? 25.0 : 1.0);
  const double dt = 1.0 / o.rate_hz;
  const auto frames = static_cast<std::size_t>(std::floor(t.plan.duration_s / dt)) + 1;
  t.csv.t_s.reserve(frames);
  t.csv.position_m.reserve(frames);
  if (o.write_true_velocity) t.csv.velocity_true_mps.reserve(frames);
  int occluded = 0, repeating = 0;
  for (std::size_t k = 0; k < frames; ++k) {
    const double time = static_cast<double>(k) * dt;
    if (occluded == 0 && rng.chance(occlusion_rate * dt)) {
      // Occlusions are mostly brief (a hand over a marker), sometimes longer.
      occluded = rng.chance(0.15) ? rng.uniform_int(20, 80) : rng.uniform_int(1, 12);
    }
    if (occluded > 0) {
      --occluded;
      ++t.missing_frames;
      continue;
    }
    if (repeating == 0 && !t.csv.position_m.empty() && rng.chance(o.repeat_prob)) repeating = rng.uniform_int(1, 3);
    Vec3 p;
    const sim::TablePose q = sim::pose_at(t.plan, time);
    if (repeating > 0) {
      --repeating;
      ++t.missing_frames;
      p = t.csv.position_m.back();
    } else {
      p = {q.x_m + sigma * rng.normal(), q.y_m + sigma * rng.normal(), q.z_m + sigma * rng.normal()};
    }
    // The motion's own velocity (closed form, no capture noise): eval's exact "true" target.
    if (o.write_true_velocity) t.csv.velocity_true_mps.push_back({q.vx_mps, q.vy_mps, q.vz_mps});
    // Written with 4 decimals; keep the stored time identical to what a reader gets back.
    t.csv.t_s.push_back(std::round(time * 1e4) / 1e4);
    t.csv.position_m.push_back(p);
  }
  char name[96];
  std::snprintf(name, sizeof name, "trials/d%02d_%s_r%d.csv", dyad,
                std::string(sim::task_name(t.plan.task)).c_str(), rep + 1);
  t.row.file = name;
  t.row.dyad = dyad;
  t.row.test = dyad >= o.dyads - o.test_dyads;
  t.row.task = std::string(sim::task_name(t.plan.task));
  t.row.rep = rep + 1;
  t.row.follower = std::string(sim::follower_name(follower));
  t.row.bad = static_cast<double>(t.missing_frames) > o.bad_missing_fraction * static_cast<double>(frames);
  return t;
}

SynthSummary synth_dataset(const std::string& out_dir, const SynthOptions& o,
                           const std::function<void(int, int)>& progress) {
  if (o.test_dyads < 0 || o.test_dyads > o.dyads - 2) {
    std::ostringstream m;
    m << "synth: test dyads (--test-dyads) = " << o.test_dyads << ", expected 0.." << o.dyads - 2
      << " (two development dyads must remain for training and validation)";
    throw DataError(m.str());
  }
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(out_dir) / "trials", ec);
  if (ec) {
    std::ostringstream m;
    m << out_dir << "/trials: cannot create directory (" << ec.message() << ")";
    throw DataError(m.str());
  }
  SynthSummary s;
  std::vector<ManifestRow> rows;
  const int total = o.dyads * sim::kTaskCount * o.reps;
  for (int d = 0; d < o.dyads; ++d) {
    for (int task = 0; task < sim::kTaskCount; ++task) {
      for (int r = 0; r < o.reps; ++r) {
        const SynthTrial t = synth_trial(o, d, task, r);
        write_trial_csv((std::filesystem::path(out_dir) / t.row.file).string(), t.csv);
        rows.push_back(t.row);
        ++s.trials;
        s.bad += t.row.bad ? 1 : 0;
        s.test += t.row.test ? 1 : 0;
        s.rows += t.csv.t_s.size();
        s.missing += t.missing_frames;
        if (progress) progress(s.trials, total);
      }
    }
  }
  write_manifest((std::filesystem::path(out_dir) / "manifest.csv").string(), rows);
  return s;
}

}  // namespace tandem::data
