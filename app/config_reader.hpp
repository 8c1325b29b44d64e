#pragma once
// Internal to the config loader (app/config.cpp): reads one YAML mapping with range and type
// checks, remembers which keys were consumed, and reports the rest as unknown. Every message
// carries file, line and the dotted key so a user can jump straight to it:
//   "FILE:LINE: 'section.key': expected WHAT, got VALUE"
#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace tandem::app::config_detail {

// Whole-string numeric parse: "12abc", "", " 3" and out-of-range values all fail.
template <typename T>
bool parse_full(const std::string& s, T& out) {
  if (s.empty() || s.front() == ' ') return false;
  std::size_t used = 0;
  try {
    if constexpr (std::is_same_v<T, long long>) {
      out = std::stoll(s, &used, 10);
    } else if constexpr (std::is_same_v<T, unsigned long long>) {
      if (s.front() == '-') return false;
      out = std::stoull(s, &used, 10);
    } else {
      out = std::stod(s, &used);
    }
  } catch (...) {
    return false;
  }
  return used == s.size();
}

class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string prefix, const std::string& file,
            std::vector<std::string>& errors)
      : node_(node), prefix_(std::move(prefix)), file_(file), errors_(errors) {}

  void integer(const char* key, std::int64_t& out, std::int64_t lo, std::int64_t hi);
  void integer(const char* key, int& out, int lo, int hi);
  // Seconds in [0, 86400], or `plan` (kDurationPlan).
  void duration(const char* key, double& out);
  void unsigned64(const char* key, std::uint64_t& out);
  void number(const char* key, double& out, double lo, double hi);
  void boolean(const char* key, bool& out);
  void string(const char* key, std::string& out);
  template <typename E>
  void choice(const char* key, E& out, std::initializer_list<std::pair<const char*, E>> options) {
    const YAML::Node v = take(key);
    if (!v) return;
    const std::string s = v.IsScalar() ? v.Scalar() : std::string();
    for (const auto& [name, value] : options) {
      if (v.IsScalar() && s == name) {
        out = value;
        return;
      }
    }
    std::string want = "one of ";
    bool first = true;
    for (const auto& o : options) {
      want += first ? "" : ", ";
      want += o.first;
      first = false;
    }
    error(v, key, want, v.IsScalar() ? quote(s) : describe(v));
  }
  void int_list(const char* key, std::vector<int>& out, std::size_t count, int lo, int hi);
  void joint_array(const char* key, std::array<double, 7>& out, double lo, double hi) {
    number_list(key, out, "7 numbers (s0 s1 e0 e1 w0 w1 w2)", lo, hi);
  }
  void vec3(const char* key, std::array<double, 3>& out, double lo, double hi) {
    number_list(key, out, "3 numbers (x y z)", lo, hi);
  }
  // An integer key now derived from others: accepted only with the value `derived` they give
  // (an installed config file keeps an old key across upgrades), refused otherwise naming what
  // replaced it; not offered in the unknown-key list.
  void retired_integer(const char* key, std::int64_t derived, const std::string& replaced_by);
  // Returns a reader for a nested mapping, or a reader over nothing when the key is absent or
  // not a mapping (the latter is reported).
  MapReader section(const char* key);
  // Unknown keys: everything in the mapping that no reader call consumed.
  void finish();

 private:
  template <std::size_t N>
  void number_list(const char* key, std::array<double, N>& out, const char* what, double lo,
                   double hi) {
    const YAML::Node v = take(key);
    if (!v) return;
    std::ostringstream want;
    want << "a list of " << what << " in [" << lo << ", " << hi << "]";
    if (!v.IsSequence() || v.size() != N) return error(v, key, want.str(), describe(v));
    std::array<double, N> parsed{};
    std::size_t i = 0;
    for (const auto& item : v) {
      const std::string s = item.IsScalar() ? item.Scalar() : std::string();
      if (!parse_full(s, parsed[i]) || !std::isfinite(parsed[i]) || parsed[i] < lo ||
          parsed[i] > hi) {
        return error(item, key, want.str(), item.IsScalar() ? quote(s) : describe(item));
      }
      ++i;
    }
    out = parsed;
  }
  YAML::Node take(const char* key);
  YAML::Node find(const char* key) const;
  std::string dotted(const char* key) const;
  std::string where(const YAML::Node& n) const;
  static std::string quote(const std::string& s) { return "\"" + s + "\""; }
  static std::string describe(const YAML::Node& n);
  void error(const YAML::Node& n, const char* key, const std::string& want, const std::string& got);

  YAML::Node node_;
  std::string prefix_;
  const std::string& file_;
  std::vector<std::string>& errors_;
  std::vector<std::string> seen_;
  std::vector<std::string> retired_;
};

}  // namespace tandem::app::config_detail
