#include "app/config_reader.hpp"

#include "app/config.hpp"

namespace tandem::app::config_detail {

void MapReader::integer(const char* key, std::int64_t& out, std::int64_t lo, std::int64_t hi) {
  const YAML::Node v = take(key);
  if (!v) return;
  std::ostringstream want;
  want << "an integer in [" << lo << ", " << hi << "]";
  if (!v.IsScalar()) return error(v, key, want.str(), describe(v));
  const std::string s = v.Scalar();
  long long parsed = 0;
  if (!parse_full(s, parsed) || parsed < lo || parsed > hi) {
    return error(v, key, want.str(), quote(s));
  }
  out = parsed;
}

void MapReader::integer(const char* key, int& out, int lo, int hi) {
  std::int64_t tmp = out;
  integer(key, tmp, lo, hi);
  out = static_cast<int>(tmp);
}

void MapReader::duration(const char* key, double& out) {
  const YAML::Node v = take(key);
  if (!v) return;
  const char* want = "seconds in [0, 86400] (0 = until SIGTERM) or plan (the task's whole plan)";
  if (!v.IsScalar()) return error(v, key, want, describe(v));
  const std::string s = v.Scalar();
  double parsed = 0;
  if (s == "plan") {
    out = kDurationPlan;
  } else if (parse_full(s, parsed) && std::isfinite(parsed) && parsed >= 0 && parsed <= 86400) {
    out = parsed;
  } else {
    error(v, key, want, quote(s));
  }
}

void MapReader::unsigned64(const char* key, std::uint64_t& out) {
  const YAML::Node v = take(key);
  if (!v) return;
  const char* want = "an unsigned integer in [0, 18446744073709551615]";
  if (!v.IsScalar()) return error(v, key, want, describe(v));
  const std::string s = v.Scalar();
  unsigned long long parsed = 0;
  if (!parse_full(s, parsed)) return error(v, key, want, quote(s));
  out = parsed;
}

void MapReader::number(const char* key, double& out, double lo, double hi) {
  const YAML::Node v = take(key);
  if (!v) return;
  std::ostringstream want;
  want << "a number in [" << lo << ", " << hi << "]";
  if (!v.IsScalar()) return error(v, key, want.str(), describe(v));
  const std::string s = v.Scalar();
  double parsed = 0.0;
  if (!parse_full(s, parsed) || !std::isfinite(parsed) || parsed < lo || parsed > hi) {
    return error(v, key, want.str(), quote(s));
  }
  out = parsed;
}

void MapReader::boolean(const char* key, bool& out) {
  const YAML::Node v = take(key);
  if (!v) return;
  const std::string s = v.IsScalar() ? v.Scalar() : std::string();
  if (s == "true") {
    out = true;
  } else if (s == "false") {
    out = false;
  } else {
    error(v, key, "true or false", v.IsScalar() ? quote(s) : describe(v));
  }
}

void MapReader::string(const char* key, std::string& out) {
  const YAML::Node v = take(key);
  if (!v) return;
  if (!v.IsScalar()) return error(v, key, "a string", describe(v));
  out = v.Scalar();
}

void MapReader::int_list(const char* key, std::vector<int>& out, std::size_t count, int lo,
                         int hi) {
  const YAML::Node v = take(key);
  if (!v) return;
  std::ostringstream want;
  want << "a list of " << count << " distinct integers in [" << lo << ", " << hi << "]";
  if (!v.IsSequence() || v.size() != count) return error(v, key, want.str(), describe(v));
  std::vector<int> parsed;
  for (const auto& item : v) {
    long long x = 0;
    const std::string s = item.IsScalar() ? item.Scalar() : std::string();
    bool duplicate = false;
    const bool good = parse_full(s, x);
    for (int p : parsed) duplicate = duplicate || p == x;
    if (!good || x < lo || x > hi || duplicate) {
      return error(item, key, want.str(), item.IsScalar() ? quote(s) : describe(item));
    }
    parsed.push_back(static_cast<int>(x));
  }
  out = parsed;
}

void MapReader::retired_integer(const char* key, std::int64_t derived,
                                const std::string& replaced_by) {
  retired_.emplace_back(key);
  const YAML::Node v = find(key);
  if (!v) return;
  long long parsed = 0;
  if (v.IsScalar() && parse_full(v.Scalar(), parsed) && parsed == derived) return;
  error(v, key, std::to_string(derived) + " or no such key (" + replaced_by + ")",
        v.IsScalar() ? quote(v.Scalar()) : describe(v));
}

MapReader MapReader::section(const char* key) {
  YAML::Node v = take(key);
  if (v && !v.IsMap() && !v.IsNull()) {
    error(v, key, "a mapping", describe(v));
    v = YAML::Node();
  }
  return MapReader(v && v.IsMap() ? v : YAML::Node(), dotted(key), file_, errors_);
}

void MapReader::finish() {
  if (!node_ || !node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
    bool known = false;
    for (const auto& s : seen_) known = known || s == k;
    for (const auto& s : retired_) known = known || s == k;  // reported by retired()
    if (known) continue;
    std::string expected;
    for (const auto& s : seen_) expected += (expected.empty() ? "" : ", ") + s;
    errors_.push_back(where(kv.first) + "unknown key '" + dotted(k.c_str()) +
                      "' (expected one of: " + expected + ")");
  }
}

YAML::Node MapReader::take(const char* key) {
  seen_.emplace_back(key);
  return find(key);
}

YAML::Node MapReader::find(const char* key) const {
  if (!node_ || !node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  for (const auto& kv : node_) {
    if (kv.first.IsScalar() && kv.first.Scalar() == key) return kv.second;
  }
  return YAML::Node(YAML::NodeType::Undefined);
}

std::string MapReader::dotted(const char* key) const {
  return prefix_.empty() ? std::string(key) : prefix_ + "." + key;
}

std::string MapReader::where(const YAML::Node& n) const {
  const YAML::Mark m = n.Mark();
  if (m.line < 0) return file_ + ": ";
  return file_ + ":" + std::to_string(m.line + 1) + ": ";
}

std::string MapReader::describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "nothing (null)";
    case YAML::NodeType::Scalar:
      return quote(n.Scalar());
    case YAML::NodeType::Sequence:
      return "a list of " + std::to_string(n.size());
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Undefined:
      return "nothing";
  }
  return "?";
}

void MapReader::error(const YAML::Node& n, const char* key, const std::string& want,
                      const std::string& got) {
  errors_.push_back(where(n) + "'" + dotted(key) + "': expected " + want + ", got " + got);
}

}  // namespace tandem::app::config_detail
