#pragma once
// Trial CSV (`t_s,x_m,y_m,z_m`) and manifest (`file,dyad,task,rep,follower,bad`) files; the
// format is described in tools/data/FORMAT.md. Columns are found by header name (any order,
// extra columns ignored). Every error throws DataError "<file>:<line>: <what>, expected <what>".
#include <string>
#include <string_view>
#include <vector>

#include "tools/data/dataset.hpp"

namespace tandem::data {

struct TrialCsv {
  std::vector<double> t_s;
  std::vector<Vec3> position_m;
  // Optional columns vx_true_mps, vy_true_mps, vz_true_mps: the exact velocity of the motion
  // (synthetic trials only; a capture system cannot know it). Empty, or one per row.
  std::vector<Vec3> velocity_true_mps;
};

// Rejects: missing file, missing column, wrong field count, empty or non-numeric or non-finite
// value, time not strictly increasing, only some of the three true-velocity columns.
TrialCsv read_trial_csv(const std::string& path);
// Times with `time_decimals` decimals (4 = 0.1 ms suits 200 Hz; the importer writes 6 so rates
// above 5 kHz keep strictly increasing times); positions always with 6 (1 um). The true-velocity
// columns are written only when velocity_true_mps is not empty, with 7 decimals (0.1 um/s).
void write_trial_csv(const std::string& path, const TrialCsv& trial, int time_decimals = 4);

// One CSV line split at commas, each field trimmed of blanks and a trailing '\r' (the parsing
// the readers here use; shared with the motion-capture importer).
std::vector<std::string_view> split_csv_line(std::string_view line);

struct ManifestRow {
  std::string file;
  int dyad = 0;
  std::string task;
  int rep = 0;
  std::string follower;
  bool bad = false;
  // Held-out test trial (column `split` = test): only evaluation loads it, see
  // PreprocessOptions::include_test. Absent column or `dev`: train/validation data.
  bool test = false;
};

std::vector<ManifestRow> read_manifest(const std::string& path);
void write_manifest(const std::string& path, const std::vector<ManifestRow>& rows);

}  // namespace tandem::data
