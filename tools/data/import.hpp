#pragma once
// Motion-capture exports -> trials of the dataset format (tools/data/FORMAT.md, section
// "Importing motion capture"): a CSV with a column mapping, or a BVH file's root translation.
// Offline code; every problem throws DataError naming the file, the line (and column) and what
// was expected.
//
// Clean-up, in this order, on the frames of one input:
// - occluded: an empty or nan field in a mapped column -> the row is dropped (counted);
// - same time as the previous row: identical (same mapped values) -> dropped as a duplicate;
//   different -> the first row of that time is kept, later ones dropped and counted conflicting;
// - time going backwards -> error;
// - jumps (marker swaps): a frame whose implied speed from the last kept frame exceeds
//   max_speed_mps starts a run that is dropped if the track comes back: a frame less than
//   max_jump_s after the run's first one jumps again (above max_speed_mps from the frame before
//   it) and lands within max_speed_mps of the last kept frame. The returning frame is kept. A
//   jump that does not come back is kept: it cannot be told from a real step.
// Dropped rows become gaps, which load_dataset interpolates or splits at (max_gap_s) as for
// any occlusion.
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "tools/data/csv.hpp"
#include "tools/data/dataset.hpp"

namespace tandem::data {

// The input axis that points up, possibly negated ("z", "y", "-y", "+x" ...).
struct UpAxis {
  int axis = 2;  // 0 = x, 1 = y, 2 = z
  bool negated = false;
};
// Throws DataError "<what>: '<text>', expected ..." (`what` names the option for messages).
UpAxis parse_up_axis(const std::string& text, const std::string& what = "--up");
// "m", "cm", "mm", "in" -> metres per input unit.
double parse_length_unit(const std::string& text, const std::string& what = "--units");

// A rotation from a right-handed input frame with `up` to the right-handed z-up output frame
// (indices mod 3, a = up.axis):
//   +a: (x, y, z)_out = ( p[a+1],  p[a+2],  p[a])   (z up: identity; y up: (z, x, y))
//   -a: (x, y, z)_out = ( p[a+1], -p[a+2], -p[a])   (the same turned 180 deg about x_out)
Vec3 to_z_up(const Vec3& p, UpAxis up);

struct CleanOptions {
  double metres_per_unit = 1.0;
  UpAxis up{};
  double max_speed_mps = 10.0;  // far above carried-table or walking speed (~2 m/s)
  double max_jump_s = 0.25;     // longest jumped-away run that is removed
};

struct CsvMapping {
  std::string time_column;  // empty: rows are frames at rate_hz (blank lines are not frames)
  double rate_hz = 0;
  // One marker (x, y, z column names) or several, whose midpoint is the object centre. A name
  // "#N" is the N-th column (1-based), for exports whose headers repeat names.
  std::vector<std::array<std::string, 3>> markers;
  std::size_t skip_lines = 0;  // lines before the header row (exporter preamble)
};

struct ImportStats {
  std::size_t rows_in = 0;      // frames in the input
  std::size_t duplicates = 0;   // same time, identical values: dropped
  std::size_t conflicting = 0;  // same time, other values: dropped (first kept)
  std::size_t occluded = 0;     // empty / nan fields: dropped
  std::size_t jump_rows = 0;    // rows removed as jumps ...
  std::size_t jump_runs = 0;    // ... in this many runs
  std::size_t rows_out = 0;
  double duration_s = 0;        // last - first written time
  double rate_hz = 0;           // 1 / mean of the input's time steps up to 1.5x their median
};

struct ImportedTrial {
  TrialCsv trial;  // times as in the input (rate: frame index / rate), positions in m, z up
  ImportStats stats;
};

ImportedTrial import_csv(const std::string& path, const CsvMapping& mapping, const CleanOptions& clean);
ImportedTrial import_bvh(const std::string& path, const CleanOptions& clean);

// One input frame before clean-up (file units and axes); `occluded` frames carry no position.
struct RawFrame {
  std::size_t line = 0;
  double t_s = 0;
  Vec3 p{};
  bool occluded = false;
};
// The clean-up above, then units and axes; shared by the CSV and BVH readers. Throws when no
// two frames are left.
ImportedTrial clean_frames(const std::string& path, const std::vector<RawFrame>& frames,
                           const CleanOptions& clean);

// The manifest of `dir` that new trials are added to: empty for a new dataset; the existing
// rows with `append`; without `append` an existing manifest.csv is refused.
std::vector<ManifestRow> manifest_to_extend(const std::string& dir, bool append);
// Writes dir/trials/... for each new row (file = "trials/<name>.csv"), then dir/manifest.csv
// with `existing` followed by the new rows. Refuses a trial file that exists or is listed
// already, and manifest fields that would break the CSV (commas, line breaks, empty).
void write_imported(const std::string& dir, const std::vector<ManifestRow>& existing,
                    const std::vector<std::pair<ManifestRow, TrialCsv>>& added);

}  // namespace tandem::data
