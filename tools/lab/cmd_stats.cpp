// tandem-lab stats: the motion statistics a predictor is sensitive to (speed distribution,
// velocity spectrum, acceleration RMS, constant-velocity error vs horizon) of a dataset, after
// eval's preprocessing, for the causal filter's velocity and a zero-phase velocity. Used to
// compare the synthetic motion model with real recordings (docs/results.md, motion model v5).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "tools/data/args.hpp"
#include "tools/data/motion_stats.hpp"
#include "tools/lab/lab.hpp"

namespace tandem::lab {
namespace {

constexpr const char* kUsage =
    "usage: tandem-lab stats --data DIR [--whole] [--out OUTDIR]\n"
    "  loads DIR like eval (200 Hz grid, causal filter) and prints, for the filtered velocity\n"
    "  ('filt', what predictors see) and a zero-phase central-difference velocity ('zp'):\n"
    "  horizontal/vertical speed (mean, p10/50/90/99, share at rest < 0.05 m/s), acceleration\n"
    "  RMS, Welch velocity PSD band shares and centroid, and the constant-velocity MSE at\n"
    "  h = 1..100 (absolute, and / (2 var) = 1 - autocorrelation)\n"
    "  --whole   one set 'all' only (default: 'all' plus one set per manifest task)\n"
    "  --out     writes OUTDIR/stats.json, cv_<set>.csv and spectrum_<set>.csv\n";

struct SetStats {
  std::string name;
  data::MotionStats filt, zp;
};

void write_file(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f) throw data::DataError(path + ": cannot write");
}

void print_set(const SetStats& s) {
  const data::MotionStats* m[2] = {&s.filt, &s.zp};
  std::printf("\n== %s: %zu series, %.1f s\n", s.name.c_str(), s.filt.series, s.filt.duration_s);
  std::printf("%-26s %10s %10s\n", "", "filt", "zp");
  const auto row = [&](const char* label, auto get) {
    std::printf("%-26s %10.4g %10.4g\n", label, get(*m[0]), get(*m[1]));
  };
  row("speed_h mean [m/s]", [](const data::MotionStats& x) { return x.horizontal.mean; });
  row("speed_h p10", [](const data::MotionStats& x) { return x.horizontal.p10; });
  row("speed_h p50", [](const data::MotionStats& x) { return x.horizontal.p50; });
  row("speed_h p90", [](const data::MotionStats& x) { return x.horizontal.p90; });
  row("speed_h p99", [](const data::MotionStats& x) { return x.horizontal.p99; });
  row("speed_h rest share", [](const data::MotionStats& x) { return x.horizontal.rest_fraction; });
  row("speed_v mean [m/s]", [](const data::MotionStats& x) { return x.vertical.mean; });
  row("speed_v p50", [](const data::MotionStats& x) { return x.vertical.p50; });
  row("speed_v p90", [](const data::MotionStats& x) { return x.vertical.p90; });
  row("speed_v p99", [](const data::MotionStats& x) { return x.vertical.p99; });
  row("speed_v rest share", [](const data::MotionStats& x) { return x.vertical.rest_fraction; });
  row("acc rms h [m/s^2]", [](const data::MotionStats& x) { return x.accel_rms_horizontal_mps2; });
  row("acc rms v [m/s^2]", [](const data::MotionStats& x) { return x.accel_rms_vertical_mps2; });
  row("vel variance [(m/s)^2]", [](const data::MotionStats& x) { return x.velocity_variance; });
  using Bands = data::BandShares data::MotionStats::*;
  for (const auto& [axis, member] : {std::pair<const char*, Bands>{"h", &data::MotionStats::horizontal_bands},
                                     std::pair<const char*, Bands>{"v", &data::MotionStats::vertical_bands}}) {
    for (int b = 0; b < data::kBands; ++b) {
      char label[64];
      const auto u = static_cast<std::size_t>(b);
      std::snprintf(label, sizeof label, "band %s %g-%g Hz", axis, data::kBandEdgesHz[u], data::kBandEdgesHz[u + 1]);
      row(label, [u, m = member](const data::MotionStats& x) { return (x.*m).fraction[u]; });
    }
    char label[64];
    std::snprintf(label, sizeof label, "centroid %s [Hz]", axis);
    row(label, [m = member](const data::MotionStats& x) { return (x.*m).centroid_hz; });
  }
  for (int h : {1, 5, 10, 20, 50, 100}) {
    const auto u = static_cast<std::size_t>(h - 1);
    char label[64];
    std::snprintf(label, sizeof label, "cv mse h=%d [(m/s)^2]", h);
    row(label, [u](const data::MotionStats& x) { return x.cv_mse[u]; });
  }
  for (int h : {1, 5, 10, 20, 50, 100}) {
    const auto u = static_cast<std::size_t>(h - 1);
    char label[64];
    std::snprintf(label, sizeof label, "cv norm h=%d", h);
    row(label, [u](const data::MotionStats& x) { return x.cv_normalized[u]; });
  }
}

void write_outputs(const std::string& dir, const std::vector<SetStats>& sets) {
  std::filesystem::create_directories(dir);
  std::ostringstream j;
  j << "{";
  for (std::size_t i = 0; i < sets.size(); ++i) {
    const SetStats& s = sets[i];
    j << (i ? ",\n" : "\n") << '"' << s.name << "\": {\n \"filtered\": " << data::motion_stats_json(s.filt)
      << ",\n \"zero_phase\": " << data::motion_stats_json(s.zp) << "}";
    std::ostringstream cv;
    cv << "h,cv_mse_filt,cv_norm_filt,cv_mse_zp,cv_norm_zp\n";
    char buf[160];
    for (std::size_t h = 0; h < s.filt.cv_mse.size(); ++h) {
      std::snprintf(buf, sizeof buf, "%zu,%.6g,%.6g,%.6g,%.6g\n", h + 1, s.filt.cv_mse[h], s.filt.cv_normalized[h],
                    s.zp.cv_mse[h], s.zp.cv_normalized[h]);
      cv << buf;
    }
    write_file(dir + "/cv_" + s.name + ".csv", cv.str());
    std::ostringstream sp;
    sp << "freq_hz,psd_x_filt,psd_y_filt,psd_z_filt,psd_x_zp,psd_y_zp,psd_z_zp\n";
    for (std::size_t k = 0; k < s.filt.freq_hz.size(); ++k) {
      std::snprintf(buf, sizeof buf, "%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", s.filt.freq_hz[k], s.filt.psd[0][k],
                    s.filt.psd[1][k], s.filt.psd[2][k], s.zp.psd[0][k], s.zp.psd[1][k], s.zp.psd[2][k]);
      sp << buf;
    }
    write_file(dir + "/spectrum_" + s.name + ".csv", sp.str());
  }
  j << "\n}\n";
  write_file(dir + "/stats.json", j.str());
}

int run_stats(int argc, char** argv) {
  data::Args args(argc, argv, {"data", "out"}, {"whole"});
  if (args.help()) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  args.require("data");
  if (!args.ok()) {
    std::fprintf(stderr, "tandem-lab stats: %s\n%s", args.error().c_str(), kUsage);
    return 2;
  }
  try {
    const data::Dataset ds = data::load_dataset(args.text("data"));
    std::map<std::string, std::vector<std::size_t>> groups;
    std::vector<std::size_t> all;
    for (std::size_t i = 0; i < ds.trials.size(); ++i) {
      all.push_back(i);
      if (!args.has("whole")) groups[ds.trials[i].task].push_back(i);
    }
    std::vector<SetStats> sets;
    const auto add = [&](const std::string& name, const std::vector<std::size_t>& idx) {
      sets.push_back({name, data::motion_stats(data::filtered_series(ds, idx)),
                      data::motion_stats(data::zero_phase_series(ds, idx))});
    };
    add("all", all);
    for (const auto& [task, idx] : groups) add(task, idx);
    std::printf("stats: %s: %zu trial segments, %zu samples (%d bad trials dropped)\n", ds.dir.c_str(),
                ds.trials.size(), ds.total_samples(), ds.dropped_bad);
    for (const SetStats& s : sets) print_set(s);
    if (args.has("out")) write_outputs(args.text("out"), sets);
  } catch (const data::DataError& e) {
    std::fprintf(stderr, "tandem-lab stats: %s\n", e.what());
    return 1;
  }
  return 0;
}

const Registrar kRegistrar{Command{"stats", "motion statistics: speed, spectrum, cv error vs horizon", run_stats}};

}  // namespace
}  // namespace tandem::lab
