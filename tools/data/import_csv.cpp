// The CSV side of the importer: a header row (after skip_lines), columns found by name or by
// "#N", one frame per non-blank row.
#include <cmath>
#include <sstream>
#include <string_view>

#include "tools/data/import.hpp"
#include "tools/data/import_util.hpp"

namespace tandem::data {
namespace {

using detail::fail_at;

std::string_view unquote(std::string_view s) {
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') return s.substr(1, s.size() - 2);
  return s;
}

std::vector<std::string_view> fields_of(std::string_view line) {
  std::vector<std::string_view> f = split_csv_line(line);
  for (auto& s : f) s = unquote(s);
  return f;
}

struct Column {
  std::size_t index = 0;
  std::string label;  // for messages: "column 'x' (field 3)"
};

Column find_column(const std::string& path, std::size_t header_line, const std::vector<std::string_view>& header,
                   const std::string& name, const char* role) {
  Column c;
  if (name.size() > 1 && name[0] == '#') {
    double n = 0;
    if (!detail::parse_number(std::string_view(name).substr(1), n) || n < 1 ||
        n > static_cast<double>(header.size()) || n != std::floor(n))
      fail_at(path, header_line, "column '", name, "' (", role, "), expected #1 .. #", header.size());
    c.index = static_cast<std::size_t>(n) - 1;
  } else {
    while (c.index < header.size() && header[c.index] != name) ++c.index;
    if (c.index == header.size()) {
      std::ostringstream found;
      for (std::size_t i = 0; i < header.size(); ++i) found << (i ? "," : "") << header[i];
      fail_at(path, header_line, "no column '", name, "' (", role,
              "), expected one of the header's columns: ", found.str());
    }
  }
  std::ostringstream l;
  l << "column '" << header[c.index] << "' (field " << c.index + 1 << ")";
  c.label = l.str();
  return c;
}

// false: occluded (empty or nan); throws for anything else that is not a finite number.
bool value(const std::string& path, std::size_t line, std::string_view field, const Column& c, double& v) {
  if (field.empty()) return false;
  if (!detail::parse_number(field, v) || std::isinf(v))
    fail_at(path, line, c.label, " = '", field, "', expected a finite number (empty or nan: occluded frame)");
  return !std::isnan(v);
}

}  // namespace

ImportedTrial import_csv(const std::string& path, const CsvMapping& mapping, const CleanOptions& clean) {
  if (mapping.markers.empty() || mapping.time_column.empty() == !(mapping.rate_hz > 0))
    throw DataError(path + ": CSV mapping needs marker columns and either a time column or a rate");
  const std::string text = detail::read_file_text(path, "a readable CSV file");
  std::string_view all(text);
  std::size_t line_no = 0;
  const auto next_line = [&]() {
    const std::size_t nl = all.find('\n');
    const std::string_view line = all.substr(0, nl);
    all = nl == std::string_view::npos ? std::string_view{} : all.substr(nl + 1);
    ++line_no;
    return line;
  };
  while (line_no < mapping.skip_lines && !all.empty()) next_line();
  std::vector<std::string_view> header;
  while (header.empty() && !all.empty()) {
    auto f = fields_of(next_line());
    if (!(f.size() == 1 && f[0].empty())) header = std::move(f);
  }
  if (header.empty())
    fail_at(path, line_no, "no header row", mapping.skip_lines ? " after the skipped lines" : "",
            ", expected column names");
  const std::size_t header_line = line_no;

  Column time;
  if (!mapping.time_column.empty())
    time = find_column(path, header_line, header, mapping.time_column, "--time-column");
  std::vector<std::array<Column, 3>> markers;
  for (const auto& m : mapping.markers) {
    std::array<Column, 3> cols;
    for (std::size_t k = 0; k < 3; ++k) cols[k] = find_column(path, header_line, header, m[k], "--position");
    markers.push_back(cols);
  }

  std::vector<RawFrame> frames;
  while (!all.empty()) {
    const std::string_view line = next_line();
    const auto f = fields_of(line);
    if (f.size() == 1 && f[0].empty()) continue;
    if (f.size() != header.size())
      fail_at(path, line_no, f.size(), " fields, expected ", header.size(), " as in the header (line ",
              header_line, ")");
    RawFrame r;
    r.line = line_no;
    if (mapping.time_column.empty()) {
      r.t_s = static_cast<double>(frames.size()) / mapping.rate_hz;
    } else if (!value(path, line_no, f[time.index], time, r.t_s)) {
      r.t_s = std::nan("");
    }
    for (const auto& m : markers) {
      for (std::size_t k = 0; k < 3; ++k) {
        double v = 0;
        if (value(path, line_no, f[m[k].index], m[k], v)) r.p[k] += v;
        else r.occluded = true;  // one missing marker would move a midpoint: the frame is lost
      }
    }
    for (double& c : r.p) c /= static_cast<double>(markers.size());
    frames.push_back(r);
  }
  return clean_frames(path, frames, clean);
}

}  // namespace tandem::data
