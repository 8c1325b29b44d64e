#include "tools/data/args.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace tandem::data {

Args::Args(int argc, char** argv, const std::vector<std::string>& options,
           const std::vector<std::string>& flags) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      help_ = true;
      continue;
    }
    const std::string name = a.rfind("--", 0) == 0 ? a.substr(2) : "";
    if (std::find(flags.begin(), flags.end(), name) != flags.end()) {
      given_.emplace_back(name, "");
    } else if (std::find(options.begin(), options.end(), name) != options.end()) {
      if (i + 1 >= argc) {
        error_ = "option " + a + " needs a value";
        return;
      }
      given_.emplace_back(name, argv[++i]);
    } else {
      error_ = "unknown argument '" + a + "'";
      return;
    }
  }
}

bool Args::has(const std::string& name) const {
  return std::any_of(given_.begin(), given_.end(), [&](const auto& g) { return g.first == name; });
}

std::string Args::text(const std::string& name, const std::string& fallback) const {
  for (const auto& g : given_) {
    if (g.first == name) return g.second;
  }
  return fallback;
}

std::int64_t Args::integer(const std::string& name, std::int64_t fallback, std::int64_t lo, std::int64_t hi) {
  if (!has(name)) return fallback;
  const std::string s = text(name);
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || v < lo || v > hi) {
    if (error_.empty())
      error_ = "--" + name + " '" + s + "': expected an integer in [" + std::to_string(lo) + ", " +
               std::to_string(hi) + "]";
    return fallback;
  }
  return v;
}

double Args::number(const std::string& name, double fallback, double lo, double hi) {
  if (!has(name)) return fallback;
  const std::string s = text(name);
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v) || v < lo || v > hi) {
    if (error_.empty())
      error_ = "--" + name + " '" + s + "': expected a number in [" + std::to_string(lo) + ", " +
               std::to_string(hi) + "]";
    return fallback;
  }
  return v;
}

void Args::require(const std::string& name) {
  if (!has(name) && error_.empty()) error_ = "missing required option --" + name;
}

}  // namespace tandem::data
