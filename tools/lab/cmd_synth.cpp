// tandem-lab synth: the synthetic dyad study (motion model + motion-capture artefacts) written
// in the trial CSV + manifest format of tools/data/FORMAT.md.
#include <chrono>
#include <cstdio>

#include "tools/data/args.hpp"
#include "tools/data/synth.hpp"
#include "tools/lab/lab.hpp"

namespace tandem::lab {
namespace {

constexpr const char* kUsage =
    "usage: tandem-lab synth --out DIR [--seed N] [--dyads 20] [--reps 3] [--test-dyads 4]\n"
    "                        [--no-true-velocity]\n"
    "  writes DIR/manifest.csv and DIR/trials/*.csv: dyads x 12 tasks x reps trials at 200 Hz\n"
    "  (format: tools/data/FORMAT.md). Deterministic for a seed. The last --test-dyads dyads are\n"
    "  the held-out test set (manifest split = test): train never loads them, eval scores them.\n"
    "  Trials carry the motion's exact velocity (vx_true_mps..), eval's 'true' target;\n"
    "  --no-true-velocity writes positions only (t_s,x_m,y_m,z_m), as before.\n";

int run_synth(int argc, char** argv) {
  data::Args args(argc, argv, {"out", "seed", "dyads", "reps", "test-dyads"}, {"no-true-velocity"});
  if (args.help()) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  args.require("out");
  data::SynthOptions o;
  o.seed = static_cast<std::uint64_t>(args.integer("seed", 1, 0, INT64_MAX));
  o.dyads = static_cast<int>(args.integer("dyads", 20, 1, 1000));
  o.reps = static_cast<int>(args.integer("reps", 3, 1, 100));
  o.test_dyads = static_cast<int>(args.integer("test-dyads", 4, 0, 1000));
  o.write_true_velocity = !args.has("no-true-velocity");
  if (!args.ok()) {
    std::fprintf(stderr, "tandem-lab synth: %s\n%s", args.error().c_str(), kUsage);
    return 2;
  }
  const std::string out = args.text("out");
  const auto t0 = std::chrono::steady_clock::now();
  try {
    const data::SynthSummary s = data::synth_dataset(out, o, [](int done, int total) {
      if (done % 12 == 0 || done == total) {
        std::fprintf(stderr, "\rsynth: %d/%d trials", done, total);
        std::fflush(stderr);
      }
    });
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "\n");
    std::printf("synth: %d trials (%d bad, %d of the %d test dyads), %zu rows, %zu missing/repeated frames, %.1f s -> %s\n",
                s.trials, s.bad, s.test, o.test_dyads, s.rows, s.missing, secs, out.c_str());
  } catch (const data::DataError& e) {
    std::fprintf(stderr, "\ntandem-lab synth: %s\n", e.what());
    return 1;
  }
  return 0;
}

const Registrar kRegistrar{Command{"synth", "synthetic dyad study: trial CSVs + manifest", run_synth}};

}  // namespace
}  // namespace tandem::lab
