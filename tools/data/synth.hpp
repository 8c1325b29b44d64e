#pragma once
// Synthetic study: dyads x 12 tasks x reps trials from the dyad motion model
// (hal/sim/dyad_motion.hpp), sampled at 200 Hz as a motion-capture system would record them:
// white noise on the table centre, occasional repeated (frozen) frames, occlusion gaps (rows
// missing), and trials with too many missing frames flagged bad. Deterministic for a seed.
#include <cstdint>
#include <functional>
#include <string>

#include "hal/sim/dyad_motion.hpp"
#include "tools/data/csv.hpp"

namespace tandem::data {

struct SynthOptions {
  std::uint64_t seed = 1;
  int dyads = 20;
  int reps = 3;
  // The last test_dyads dyads are the held-out test set (manifest split = test): fixed before
  // anything was measured on them, and no seed moves them. Styles are drawn i.i.d. per dyad, so
  // the last ones are as typical as any.
  int test_dyads = 4;
  double rate_hz = 200.0;
  double noise_min_m = 0.0001;  // per-trial capture noise std drawn in [min, max]
  double noise_max_m = 0.0003;  // a calibrated optical system (Vicon/OptiTrack class)
  double repeat_prob = 0.003;    // per frame: the system re-sends the previous frame
  double occlusion_per_s = 0.08; // occlusion events per second (short: 1-30 frames)
  double poor_tracking_prob = 0.04;  // trials with 25x the occlusions (most end up bad)
  double bad_missing_fraction = 0.05;  // more missing frames than this -> bad
  // Columns vx_true_mps.. with the motion's exact velocity at each row's time (FORMAT.md), the
  // target eval scores as "true"; off: the plain t_s,x_m,y_m,z_m files of earlier versions.
  bool write_true_velocity = true;
};

struct SynthTrial {
  ManifestRow row;
  TrialCsv csv;
  sim::TrialPlan plan;
  std::size_t missing_frames = 0;
};

// One trial: dyad in [0, dyads), task in [0, kTaskCount), rep in [0, reps).
SynthTrial synth_trial(const SynthOptions& options, int dyad, int task, int rep);

struct SynthSummary {
  int trials = 0;
  int bad = 0;
  int test = 0;  // trials of the held-out test dyads
  std::size_t rows = 0;
  std::size_t missing = 0;
};

// Writes out_dir/manifest.csv and out_dir/trials/*.csv (directories created). `progress` is
// called after every trial with (done, total). Throws DataError on I/O failure.
SynthSummary synth_dataset(const std::string& out_dir, const SynthOptions& options,
                           const std::function<void(int, int)>& progress = {});

}  // namespace tandem::data
