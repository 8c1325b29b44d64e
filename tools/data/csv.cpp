#include "tools/data/csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string_view>

namespace tandem::data {
namespace {

// Messages are built with a stream: GCC 12 raises a false -Wrestrict on chains of
// std::string operator+.
template <class... Parts>
[[noreturn]] void fail(const std::string& path, std::size_t line, const Parts&... parts) {
  std::ostringstream m;
  m << path << ':' << line << ": ";
  (m << ... << parts);
  throw DataError(m.str());
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

// A CSV file as header + rows of fields, with the line number of every row for messages.
struct Table {
  std::string path;
  std::string text;
  std::vector<std::size_t> col;  // index of each wanted column in a row, then of each optional one
  static constexpr std::size_t kAbsent = static_cast<std::size_t>(-1);  // optional column not there
  std::size_t n_fields = 0;
  std::vector<std::pair<std::size_t, std::vector<std::string_view>>> rows;
};

Table read_table(const std::string& path, const std::vector<std::string_view>& wanted,
                 const std::vector<std::string_view>& optional = {}) {
  Table t;
  t.path = path;
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, 0, "cannot open file, expected a readable CSV file");
  std::ostringstream ss;
  ss << in.rdbuf();
  t.text = ss.str();
  std::string_view all(t.text);
  std::size_t line_no = 0;
  bool have_header = false;
  std::string expected_header;
  for (auto w : wanted) {
    if (!expected_header.empty()) expected_header += ',';
    expected_header += w;
  }
  while (!all.empty()) {
    const std::size_t nl = all.find('\n');
    const std::string_view line = trim(all.substr(0, nl));
    all = nl == std::string_view::npos ? std::string_view{} : all.substr(nl + 1);
    ++line_no;
    if (line.empty()) continue;
    auto fields = split_csv_line(line);
    if (!have_header) {
      have_header = true;
      t.n_fields = fields.size();
      for (auto w : wanted) {
        std::size_t i = 0;
        while (i < fields.size() && fields[i] != w) ++i;
        if (i == fields.size())
          fail(path, line_no, "missing column '", w, "', expected header ", expected_header);
        t.col.push_back(i);
      }
      for (auto o : optional) {
        std::size_t i = 0;
        while (i < fields.size() && fields[i] != o) ++i;
        t.col.push_back(i == fields.size() ? Table::kAbsent : i);
      }
      continue;
    }
    if (fields.size() != t.n_fields)
      fail(path, line_no, fields.size(), " fields, expected ", t.n_fields, " as in the header");
    t.rows.emplace_back(line_no, std::move(fields));
  }
  if (!have_header) fail(path, line_no, "empty file, expected header ", expected_header);
  return t;
}

double to_number(const Table& t, std::size_t line, std::string_view field, std::string_view name) {
  double v = 0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
  if (field.empty() || ec != std::errc() || end != field.data() + field.size() || !std::isfinite(v))
    fail(t.path, line, "column ", name, " = '", field, "', expected a finite number");
  return v;
}

int to_int(const Table& t, std::size_t line, std::string_view field, std::string_view name) {
  int v = 0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
  if (field.empty() || ec != std::errc() || end != field.data() + field.size())
    fail(t.path, line, "column ", name, " = '", field, "', expected an integer");
  return v;
}

std::FILE* open_for_write(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) fail(path, 0, "cannot create file, expected a writable path");
  return f;
}

void close_written(std::FILE* f, const std::string& path) {
  const bool bad = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || bad) fail(path, 0, "write failed, expected space on the disk");
}

}  // namespace

std::vector<std::string_view> split_csv_line(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t from = 0;
  while (true) {
    const std::size_t comma = line.find(',', from);
    out.push_back(trim(line.substr(from, comma == std::string_view::npos ? comma : comma - from)));
    if (comma == std::string_view::npos) break;
    from = comma + 1;
  }
  return out;
}

TrialCsv read_trial_csv(const std::string& path) {
  static const std::vector<std::string_view> kCols = {"t_s", "x_m", "y_m", "z_m"};
  static const std::vector<std::string_view> kTrue = {"vx_true_mps", "vy_true_mps", "vz_true_mps"};
  const Table t = read_table(path, kCols, kTrue);
  // The true velocity is all three axes or none: a partial one would be scored as zero.
  const std::size_t present = static_cast<std::size_t>(std::count_if(
      t.col.begin() + 4, t.col.end(), [](std::size_t c) { return c != Table::kAbsent; }));
  if (present != 0 && present != kTrue.size())
    fail(path, 1, present,
         " of the columns vx_true_mps,vy_true_mps,vz_true_mps, expected all three or none");
  TrialCsv out;
  out.t_s.reserve(t.rows.size());
  out.position_m.reserve(t.rows.size());
  if (present != 0) out.velocity_true_mps.reserve(t.rows.size());
  for (const auto& [line, f] : t.rows) {
    const double time = to_number(t, line, f[t.col[0]], kCols[0]);
    if (!out.t_s.empty() && !(time > out.t_s.back()))
      fail(path, line, "t_s = ", f[t.col[0]], " not after the previous row's ", out.t_s.back(),
           ", expected strictly increasing time");
    out.t_s.push_back(time);
    out.position_m.push_back({to_number(t, line, f[t.col[1]], kCols[1]),
                              to_number(t, line, f[t.col[2]], kCols[2]),
                              to_number(t, line, f[t.col[3]], kCols[3])});
    if (present != 0) {
      out.velocity_true_mps.push_back({to_number(t, line, f[t.col[4]], kTrue[0]),
                                       to_number(t, line, f[t.col[5]], kTrue[1]),
                                       to_number(t, line, f[t.col[6]], kTrue[2])});
    }
  }
  return out;
}

void write_trial_csv(const std::string& path, const TrialCsv& trial, int time_decimals) {
  const bool with_true = !trial.velocity_true_mps.empty();
  if (with_true && trial.velocity_true_mps.size() != trial.t_s.size())
    fail(path, 0, trial.velocity_true_mps.size(), " true velocities for ", trial.t_s.size(),
         " rows, expected one per row");
  std::FILE* f = open_for_write(path);
  std::fputs(
      with_true ? "t_s,x_m,y_m,z_m,vx_true_mps,vy_true_mps,vz_true_mps\n" : "t_s,x_m,y_m,z_m\n", f);
  for (std::size_t i = 0; i < trial.t_s.size(); ++i) {
    const Vec3& p = trial.position_m[i];
    std::fprintf(f, "%.*f,%.6f,%.6f,%.6f", time_decimals, trial.t_s[i], p[0], p[1], p[2]);
    if (with_true) {
      const Vec3& v = trial.velocity_true_mps[i];
      std::fprintf(f, ",%.7f,%.7f,%.7f", v[0], v[1], v[2]);
    }
    std::fputc('\n', f);
  }
  close_written(f, path);
}

std::vector<ManifestRow> read_manifest(const std::string& path) {
  static const std::vector<std::string_view> kCols = {"file", "dyad", "task", "rep", "follower", "bad"};
  // `split` came later: manifests without it hold development trials only.
  const Table t = read_table(path, kCols, {"split"});
  std::vector<ManifestRow> out;
  for (const auto& [line, f] : t.rows) {
    ManifestRow r;
    r.file = std::string(f[t.col[0]]);
    if (r.file.empty()) fail(path, line, "column file is empty, expected a trial CSV path");
    r.dyad = to_int(t, line, f[t.col[1]], kCols[1]);
    r.task = std::string(f[t.col[2]]);
    r.rep = to_int(t, line, f[t.col[3]], kCols[3]);
    r.follower = std::string(f[t.col[4]]);
    const std::string_view bad = f[t.col[5]];
    if (bad == "1" || bad == "true") r.bad = true;
    else if (bad == "0" || bad == "false") r.bad = false;
    else fail(path, line, "column bad = '", bad, "', expected 0 or 1");
    if (t.col[6] != Table::kAbsent) {
      const std::string_view which = f[t.col[6]];
      if (which == "test") r.test = true;
      else if (which != "dev") fail(path, line, "column split = '", which, "', expected dev or test");
    }
    out.push_back(std::move(r));
  }
  return out;
}

void write_manifest(const std::string& path, const std::vector<ManifestRow>& rows) {
  std::FILE* f = open_for_write(path);
  std::fputs("file,dyad,task,rep,follower,bad,split\n", f);
  for (const auto& r : rows) {
    std::fprintf(f, "%s,%d,%s,%d,%s,%d,%s\n", r.file.c_str(), r.dyad, r.task.c_str(), r.rep,
                 r.follower.c_str(), r.bad ? 1 : 0, r.test ? "test" : "dev");
  }
  close_written(f, path);
}

}  // namespace tandem::data
