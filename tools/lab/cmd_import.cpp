// tandem-lab import: motion-capture exports (CSV with a column mapping, BVH) -> a dataset dir
// (tools/data/FORMAT.md, "Importing motion capture"). All inputs are read and cleaned before
// anything is written, so a bad input leaves the output directory untouched.
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "tools/data/args.hpp"
#include "tools/data/import.hpp"
#include "tools/lab/lab.hpp"

namespace tandem::lab {
namespace {

constexpr const char* kUsage =
    "usage: tandem-lab import --out DIR [--append] [options] INPUT...\n"
    "  INPUT          .bvh files (BVH) or anything else (CSV); --format csv|bvh overrides\n"
    "  --out DIR      dataset directory (manifest.csv + trials/<name>.csv); refused if it has a\n"
    "                 manifest.csv unless --append, which adds rows (and creates DIR if needed)\n"
    "CSV mapping (required for CSV inputs):\n"
    "  --position X,Y,Z[,X2,Y2,Z2...]  object centre columns: one marker, or several whose\n"
    "                 midpoint is used; a name '#N' is the N-th column (1-based)\n"
    "  --time-column NAME | --rate-hz R   time in seconds per row, or rows at a stated rate\n"
    "  --skip-lines N lines before the header row (exporter preamble), default 0\n"
    "Units and axes:\n"
    "  --units m|cm|mm|in   input length unit (default m)\n"
    "  --up AXIS      input axis pointing up: x|y|z, optionally signed (-y); default z for CSV,\n"
    "                 y for BVH. Mapped to z up by a rotation: +a -> (p[a+1], p[a+2], p[a]),\n"
    "                 -a -> (p[a+1], -p[a+2], -p[a]) (indices mod 3; y up: (z, x, y))\n"
    "Clean-up:\n"
    "  --max-speed-mps V  implied speed that marks a jump (marker swap), default 10\n"
    "  --max-jump-s S     a jump must come back within S to be removed, default 0.25\n"
    "Manifest (per input k = 0, 1, ...):\n"
    "  --dyad N       dyad id of every input (default: next free id + k, i.e. k in a new dir)\n"
    "  --task NAME    default: the input's file stem\n"
    "  --rep N        default 1;  --follower NAME  default real\n"
    "  --name NAME    trial file trials/NAME.csv (one input only; default: the file stem)\n";

const std::vector<std::string> kOptions = {"out",   "format", "position", "time-column", "rate-hz",
                                           "skip-lines", "units", "up", "max-speed-mps", "max-jump-s",
                                           "dyad",  "task",   "rep",      "follower",    "name"};
const std::vector<std::string> kFlags = {"append"};

bool is_option(const std::string& a) {
  for (const auto& o : kOptions) {
    if (a == "--" + o) return true;
  }
  return false;
}

// The parsed command line.
struct Plan {
  std::string out;
  bool append = false;
  std::vector<std::string> inputs;
  data::CsvMapping mapping;
  bool have_mapping = false;
  std::string units = "m", up;
  data::CleanOptions clean;
  long long dyad = -1, rep = 1;
  std::string task, follower = "real", name, format;
};

std::vector<std::array<std::string, 3>> marker_triples(const std::string& list) {
  std::vector<std::string> names;
  std::size_t from = 0;
  while (true) {
    const std::size_t c = list.find(',', from);
    names.push_back(list.substr(from, c == std::string::npos ? c : c - from));
    if (c == std::string::npos) break;
    from = c + 1;
  }
  if (names.size() % 3 != 0 || list.empty())
    throw data::DataError("--position '" + list + "': expected column names in groups of three (x,y,z per marker)");
  std::vector<std::array<std::string, 3>> out;
  for (std::size_t i = 0; i < names.size(); i += 3) {
    for (std::size_t k = 0; k < 3; ++k) {
      if (names[i + k].empty()) throw data::DataError("--position '" + list + "': empty column name");
    }
    out.push_back({names[i], names[i + 1], names[i + 2]});
  }
  return out;
}

// Returns an error message ("" = fine); sets `help` for --help.
std::string parse(int argc, char** argv, Plan& p, bool& help) {
  // Positional inputs are taken out first; data::Args takes --key value pairs only.
  std::vector<char*> opts = {argv[0]};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("-", 0) == 0 && a.size() > 1) {
      opts.push_back(argv[i]);
      if (is_option(a) && i + 1 < argc) opts.push_back(argv[++i]);
    } else {
      p.inputs.push_back(a);
    }
  }
  data::Args args(static_cast<int>(opts.size()), opts.data(), kOptions, kFlags);
  help = args.help();
  if (help) return "";
  args.require("out");
  p.out = args.text("out");
  p.append = args.has("append");
  p.format = args.text("format");
  p.mapping.time_column = args.text("time-column");
  p.mapping.rate_hz = args.number("rate-hz", 0, 1e-3, 1e7);
  p.mapping.skip_lines = static_cast<std::size_t>(args.integer("skip-lines", 0, 0, 1000000));
  p.units = args.text("units", "m");
  p.up = args.text("up");
  p.clean.max_speed_mps = args.number("max-speed-mps", p.clean.max_speed_mps, 1e-6, 1e9);
  p.clean.max_jump_s = args.number("max-jump-s", p.clean.max_jump_s, 0, 1e6);
  p.dyad = args.integer("dyad", -1, 0, 1000000000);
  p.rep = args.integer("rep", 1, 0, 1000000000);
  p.task = args.text("task");
  p.follower = args.text("follower", "real");
  p.name = args.text("name");
  if (!args.ok()) return args.error();
  if (p.inputs.empty()) return "no INPUT file given";
  if (!p.format.empty() && p.format != "csv" && p.format != "bvh")
    return "--format '" + p.format + "': expected csv or bvh";
  if (!p.name.empty() && p.inputs.size() > 1) return "--name names one trial, but " +
                                                      std::to_string(p.inputs.size()) + " inputs were given";
  if (p.name.find('/') != std::string::npos) return "--name '" + p.name + "': expected a file name without '/'";
  if (args.has("time-column") && args.has("rate-hz")) return "--time-column and --rate-hz exclude each other";
  p.have_mapping = args.has("position");
  if (p.have_mapping) p.mapping.markers = marker_triples(args.text("position"));
  data::parse_length_unit(p.units);  // validated once here; throws with the option's name
  if (!p.up.empty()) data::parse_up_axis(p.up);
  return "";
}

bool is_bvh(const Plan& p, const std::string& input) {
  if (!p.format.empty()) return p.format == "bvh";
  std::string ext = std::filesystem::path(input).extension().string();
  for (char& c : ext) c = static_cast<char>(c | 0x20);
  return ext == ".bvh";
}

int run_import(int argc, char** argv) {
  Plan p;
  bool help = false;
  try {
    const std::string err = parse(argc, argv, p, help);
    if (help) {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (!err.empty()) {
      std::fprintf(stderr, "tandem-lab import: %s\n%s", err.c_str(), kUsage);
      return 2;
    }
    for (const auto& in : p.inputs) {
      if (is_bvh(p, in)) continue;
      if (!p.have_mapping || (p.mapping.time_column.empty() && !(p.mapping.rate_hz > 0))) {
        std::fprintf(stderr, "tandem-lab import: CSV input %s needs --position and --time-column or --rate-hz\n%s",
                     in.c_str(), kUsage);
        return 2;
      }
    }
  } catch (const data::DataError& e) {
    std::fprintf(stderr, "tandem-lab import: %s\n%s", e.what(), kUsage);
    return 2;
  }
  try {
    const std::vector<data::ManifestRow> existing = data::manifest_to_extend(p.out, p.append);
    int next_dyad = 0;
    for (const auto& r : existing) next_dyad = std::max(next_dyad, r.dyad + 1);
    std::vector<std::pair<data::ManifestRow, data::TrialCsv>> added;
    std::string summary;
    for (std::size_t k = 0; k < p.inputs.size(); ++k) {
      const std::string& in = p.inputs[k];
      const bool bvh = is_bvh(p, in);
      data::CleanOptions clean = p.clean;
      clean.metres_per_unit = data::parse_length_unit(p.units);
      clean.up = data::parse_up_axis(p.up.empty() ? (bvh ? "y" : "z") : p.up);
      const data::ImportedTrial t = bvh ? data::import_bvh(in, clean) : data::import_csv(in, p.mapping, clean);
      const std::string stem = std::filesystem::path(in).stem().string();
      data::ManifestRow row;
      row.file = "trials/" + (p.name.empty() ? stem : p.name) + ".csv";
      row.dyad = static_cast<int>(p.dyad >= 0 ? p.dyad : next_dyad + static_cast<long long>(k));
      row.task = p.task.empty() ? stem : p.task;
      row.rep = static_cast<int>(p.rep);
      row.follower = p.follower;
      const data::ImportStats& s = t.stats;
      char line[2048];
      std::snprintf(line, sizeof line,
                    "import: %s -> %s/%s (dyad %d, task %s): %zu rows in, %zu duplicates, %zu conflicting, "
                    "%zu occluded, %zu jump rows (%zu runs) dropped; %zu rows out, %.3f s at %.2f Hz\n",
                    in.c_str(), p.out.c_str(), row.file.c_str(), row.dyad, row.task.c_str(), s.rows_in,
                    s.duplicates, s.conflicting, s.occluded, s.jump_rows, s.jump_runs, s.rows_out, s.duration_s,
                    s.rate_hz);
      summary += line;
      added.emplace_back(std::move(row), t.trial);
    }
    data::write_imported(p.out, existing, added);
    std::fputs(summary.c_str(), stdout);  // only once everything is written
  } catch (const data::DataError& e) {
    std::fprintf(stderr, "tandem-lab import: %s\n", e.what());
    return 1;
  }
  return 0;
}

const Registrar kRegistrar{Command{"import", "motion-capture CSV / BVH exports -> a dataset dir", run_import}};

}  // namespace
}  // namespace tandem::lab
