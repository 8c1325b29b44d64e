#include "app/sim/drive_sim_args.hpp"

#include <cerrno>
#include <cstdlib>

namespace tandem::drive_sim {

bool parse_int(const std::string& s, long lo, long hi, long& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s.c_str(), &end, 0);
  if (errno != 0 || *end != '\0' || v < lo || v > hi) return false;
  out = v;
  return true;
}

bool parse_fault(const std::string& spec, Fault& f, std::string& error) {
  const auto at = spec.rfind('@');
  if (at == std::string::npos) {
    error = "--fault " + spec + ": expected KIND:NODE[:CODE]@SECONDS";
    return false;
  }
  char* end = nullptr;
  f.at_s = std::strtod(spec.c_str() + at + 1, &end);
  if (*end != '\0' || !(f.at_s >= 0.0)) {
    error = "--fault " + spec + ": expected a time in seconds >= 0 after '@'";
    return false;
  }
  std::vector<std::string> parts;
  std::string body = spec.substr(0, at), cur;
  for (char ch : body) {
    if (ch == ':') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  parts.push_back(cur);
  long v = 0;
  if (parts.size() < 2 || !parse_int(parts[1], 1, 127, v)) {
    error = "--fault " + spec + ": expected a node id 1..127 after the kind";
    return false;
  }
  f.node = static_cast<int>(v);
  if (parts[0] == "emcy" && parts.size() == 3 && parse_int(parts[2], 1, 0xFFFF, v)) {
    f.kind = FaultKind::emcy;
    f.code = static_cast<std::uint16_t>(v);
  } else if (parts[0] == "kill" && parts.size() == 2) {
    f.kind = FaultKind::kill;
  } else if (parts[0] == "noheartbeat" && parts.size() == 2) {
    f.kind = FaultKind::no_heartbeat;
  } else if (parts[0] == "freeze" && parts.size() == 2) {
    f.kind = FaultKind::freeze_encoder;
  } else {
    error =
        "--fault " + spec + ": expected emcy:NODE:CODE, kill:NODE, noheartbeat:NODE or freeze:NODE";
    return false;
  }
  return true;
}

// "1,2,3" -> ids 1..127; false on anything else.
bool parse_ids(const std::string& v, std::vector<std::uint8_t>& out) {
  std::string cur;
  for (std::size_t j = 0; j <= v.size(); ++j) {
    if (j == v.size() || v[j] == ',') {
      long n = 0;
      if (!parse_int(cur, 1, 127, n)) return false;
      out.push_back(static_cast<std::uint8_t>(n));
      cur.clear();
    } else {
      cur += v[j];
    }
  }
  return true;
}

bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return *end == '\0' && std::isfinite(out);
}

bool parse_joint_bus(const std::string& v, Args::JointBus& b, std::string& error) {
  const auto colon = v.find(':');
  b.iface = v.substr(0, colon == std::string::npos ? 0 : colon);
  if (colon == std::string::npos || b.iface.empty() || !parse_ids(v.substr(colon + 1), b.ids) ||
      (b.ids.size() != 7 && b.ids.size() != 14)) {
    error = "--joint-bus " + v +
            ": expected IFACE:ID,ID,... with 7 node ids 1..127 (one arm) or 14 (both arms)";
    return false;
  }
  return true;
}

// FX,FY,FZ@START-STOP[:RAMP]
bool parse_push(const std::string& v, sim::PushProfile& p, std::string& error) {
  error = "--push " + v + ": expected FX,FY,FZ@START-STOP[:RAMP] (N; s, 0 <= START < STOP)";
  const auto at = v.find('@');
  if (at == std::string::npos) return false;
  const std::string f = v.substr(0, at), t = v.substr(at + 1);
  const auto c1 = f.find(','), c2 = f.find(',', c1 == std::string::npos ? 0 : c1 + 1);
  if (c1 == std::string::npos || c2 == std::string::npos ||
      !parse_double(f.substr(0, c1), p.force_n[0]) ||
      !parse_double(f.substr(c1 + 1, c2 - c1 - 1), p.force_n[1]) ||
      !parse_double(f.substr(c2 + 1), p.force_n[2]))
    return false;
  const auto dash = t.find('-');
  const auto colon = t.find(':');
  if (dash == std::string::npos || !parse_double(t.substr(0, dash), p.start_s) ||
      !parse_double(
          t.substr(dash + 1, colon == std::string::npos ? std::string::npos : colon - dash - 1),
          p.stop_s))
    return false;
  p.ramp_s = 0.0;
  if (colon != std::string::npos && !parse_double(t.substr(colon + 1), p.ramp_s)) return false;
  if (!p.enabled()) {
    error = "--push " + v + ": expected a non-zero force";
    return false;
  }
  if (const char* e = sim::validate(p)) {
    error = "--push " + v + ": " + e;
    return false;
  }
  return true;
}

}  // namespace tandem::drive_sim
