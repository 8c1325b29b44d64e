#pragma once
// Small helpers shared by the motion-capture readers (bvh.cpp, import*.cpp): the error message
// builder and number parsing. Not part of the data API.
#include <charconv>
#include <cstddef>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>

#include "tools/data/dataset.hpp"

namespace tandem::data::detail {

// "<path>:<line>: <parts...>" as DataError. Built with a stream: GCC 12 raises a false
// -Wrestrict on chains of std::string operator+.
template <class... Parts>
[[noreturn]] void fail_at(const std::string& path, std::size_t line, const Parts&... parts) {
  std::ostringstream m;
  m << path << ':' << line << ": ";
  (m << ... << parts);
  throw DataError(m.str());
}

// The whole file; `what` names the expected kind for the message ("a readable BVH file").
inline std::string read_file_text(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail_at(path, 0, "cannot open file, expected ", what);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Whole-field decimal number (a leading '+' allowed); nan/inf are parsed too, the caller
// decides what they mean. False when the field is not a number at all.
inline bool parse_number(std::string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && end == s.data() + s.size();
}

}  // namespace tandem::data::detail
