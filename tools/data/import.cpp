#include "tools/data/import.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "tools/data/bvh.hpp"
#include "tools/data/import_util.hpp"

namespace tandem::data {
namespace {

using detail::fail_at;

struct Valid {
  std::size_t line;
  double t_s;
  Vec3 p_m;  // output frame
};

double speed_mps(const Valid& a, const Valid& b) {
  const double d = std::hypot(b.p_m[0] - a.p_m[0], b.p_m[1] - a.p_m[1], b.p_m[2] - a.p_m[2]);
  return d / (b.t_s - a.t_s);
}

// Marks jumped-away runs (see import.hpp); returns the number of runs.
std::size_t mark_jumps(const std::vector<Valid>& v, const CleanOptions& o, std::vector<char>& drop) {
  std::size_t runs = 0, last = 0, i = 1;
  while (i < v.size()) {
    if (speed_mps(v[last], v[i]) <= o.max_speed_mps) {
      last = i++;
      continue;
    }
    // The return must itself be a jump (back): the allowed distance from `last` grows with the
    // time away, so a real step would otherwise look like a jump that came back slowly.
    const auto returns = [&](std::size_t j) {
      return speed_mps(v[j - 1], v[j]) > o.max_speed_mps && speed_mps(v[last], v[j]) <= o.max_speed_mps;
    };
    std::size_t j = i + 1;
    while (j < v.size() && v[j].t_s - v[i].t_s <= o.max_jump_s && !returns(j)) ++j;
    if (j < v.size() && v[j].t_s - v[i].t_s <= o.max_jump_s) {
      for (std::size_t k = i; k < j; ++k) drop[k] = 1;
      ++runs;
      last = j;
      i = j + 1;
    } else {
      last = i++;  // no return: a real step (or a marker re-acquired elsewhere), kept
    }
  }
  return runs;
}

bool same_values(const RawFrame& a, const RawFrame& b) {
  return a.occluded == b.occluded && (a.occluded || a.p == b.p);
}

void check_manifest_text(const std::string& manifest, const std::string& field, const std::string& value) {
  const bool blank_edge = !value.empty() && (value.front() == ' ' || value.front() == '\t' ||
                                             value.back() == ' ' || value.back() == '\t');
  if (value.empty() || value.find_first_of(",\r\n") != std::string::npos || blank_edge)
    fail_at(manifest, 0, field, " = '", value, "', expected a non-empty name without commas, line breaks ",
            "or leading/trailing blanks");
}

}  // namespace

UpAxis parse_up_axis(const std::string& text, const std::string& what) {
  std::string_view s(text);
  UpAxis up;
  if (!s.empty() && (s.front() == '-' || s.front() == '+')) {
    up.negated = s.front() == '-';
    s.remove_prefix(1);
  }
  if (s.size() != 1 || (s[0] != 'x' && s[0] != 'y' && s[0] != 'z' && s[0] != 'X' && s[0] != 'Y' && s[0] != 'Z')) {
    std::ostringstream m;
    m << what << ": '" << text << "', expected an axis x, y or z, optionally signed (e.g. -y)";
    throw DataError(m.str());
  }
  up.axis = (s[0] | 0x20) - 'x';
  return up;
}

double parse_length_unit(const std::string& text, const std::string& what) {
  if (text == "m") return 1.0;
  if (text == "cm") return 0.01;
  if (text == "mm") return 0.001;
  if (text == "in") return 0.0254;
  std::ostringstream m;
  m << what << ": '" << text << "', expected a length unit m, cm, mm or in";
  throw DataError(m.str());
}

Vec3 to_z_up(const Vec3& p, UpAxis up) {
  const auto a = static_cast<std::size_t>(up.axis);
  const double s = up.negated ? -1.0 : 1.0;
  return {p[(a + 1) % 3], s * p[(a + 2) % 3], s * p[a]};
}

ImportedTrial clean_frames(const std::string& path, const std::vector<RawFrame>& frames,
                           const CleanOptions& clean) {
  ImportedTrial out;
  ImportStats& st = out.stats;
  st.rows_in = frames.size();
  std::vector<Valid> valid;
  std::vector<double> steps_s;
  const RawFrame* prev = nullptr;  // the first row of the latest time
  for (const RawFrame& f : frames) {
    if (!std::isfinite(f.t_s)) {  // an empty time field: nothing to place the row at
      ++st.occluded;
      continue;
    }
    if (prev != nullptr && f.t_s < prev->t_s)
      fail_at(path, f.line, "time ", f.t_s, " s is before the previous row's ", prev->t_s, " s (line ",
              prev->line, "), expected non-decreasing time");
    if (prev != nullptr && f.t_s == prev->t_s) {
      ++(same_values(f, *prev) ? st.duplicates : st.conflicting);
      continue;
    }
    if (prev != nullptr) steps_s.push_back(f.t_s - prev->t_s);
    prev = &f;
    if (f.occluded) {
      ++st.occluded;
      continue;
    }
    Vec3 p = f.p;
    for (double& c : p) c *= clean.metres_per_unit;
    valid.push_back({f.line, f.t_s, to_z_up(p, clean.up)});
  }
  std::vector<char> drop(valid.size(), 0);
  st.jump_runs = mark_jumps(valid, clean, drop);
  for (std::size_t k = 0; k < valid.size(); ++k) {
    if (drop[k]) {
      ++st.jump_rows;
      continue;
    }
    // The trial is written with 1 us time resolution: closer rows would collide there.
    if (!out.trial.t_s.empty() && std::llround(valid[k].t_s * 1e6) <= std::llround(out.trial.t_s.back() * 1e6))
      fail_at(path, valid[k].line, "time ", valid[k].t_s, " s within 1 us of the previous frame's, ",
              "expected frames at least 1 us apart");
    out.trial.t_s.push_back(valid[k].t_s);
    out.trial.position_m.push_back(valid[k].p_m);
  }
  st.rows_out = out.trial.t_s.size();
  if (st.rows_out < 2)
    fail_at(path, frames.empty() ? 1 : frames.back().line, st.rows_out, " usable frames of ", st.rows_in,
            " (", st.occluded, " occluded, ", st.jump_rows, " jumped, ", st.duplicates + st.conflicting,
            " repeated times), expected at least 2");
  st.duration_s = out.trial.t_s.back() - out.trial.t_s.front();
  if (!steps_s.empty()) {
    auto mid = steps_s.begin() + static_cast<std::ptrdiff_t>(steps_s.size() / 2);
    std::nth_element(steps_s.begin(), mid, steps_s.end());
    // Mean of the regular steps (gaps left out): exporters round times, so single steps jitter
    // by the rounding and the median alone lands on a rounded value.
    const double regular = 1.5 * *mid;
    double sum = 0;
    std::size_t n = 0;
    for (double s : steps_s) {
      if (s <= regular) {
        sum += s;
        ++n;
      }
    }
    st.rate_hz = static_cast<double>(n) / sum;
  }
  return out;
}

ImportedTrial import_bvh(const std::string& path, const CleanOptions& clean) {
  const BvhRootMotion m = read_bvh_root(path);
  std::vector<RawFrame> frames(m.position.size());
  for (std::size_t k = 0; k < frames.size(); ++k) {
    frames[k].line = m.line[k];
    frames[k].t_s = static_cast<double>(k) * m.frame_time_s;
    frames[k].p = m.position[k];
  }
  return clean_frames(path, frames, clean);
}

std::vector<ManifestRow> manifest_to_extend(const std::string& dir, bool append) {
  const std::string manifest = (std::filesystem::path(dir) / "manifest.csv").string();
  if (!std::filesystem::exists(manifest)) return {};
  if (!append)
    fail_at(manifest, 0, "exists, expected a new dataset directory (--append adds to an existing one)");
  return read_manifest(manifest);
}

void write_imported(const std::string& dir, const std::vector<ManifestRow>& existing,
                    const std::vector<std::pair<ManifestRow, TrialCsv>>& added) {
  namespace fs = std::filesystem;
  const std::string manifest = (fs::path(dir) / "manifest.csv").string();
  std::set<std::string> files;
  for (const auto& r : existing) files.insert(r.file);
  for (const auto& [row, trial] : added) {
    check_manifest_text(manifest, "file", row.file);
    check_manifest_text(manifest, "task", row.task);
    check_manifest_text(manifest, "follower", row.follower);
    if (!files.insert(row.file).second || fs::exists(fs::path(dir) / row.file))
      fail_at(manifest, 0, "trial '", row.file, "' exists already, expected a new trial name (--name)");
  }
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "trials", ec);
  if (ec) fail_at((fs::path(dir) / "trials").string(), 0, "cannot create directory (", ec.message(),
                  "), expected a writable path");
  std::vector<ManifestRow> rows = existing;
  for (const auto& [row, trial] : added) {
    write_trial_csv((fs::path(dir) / row.file).string(), trial, 6);
    rows.push_back(row);
  }
  write_manifest(manifest, rows);
}

}  // namespace tandem::data
