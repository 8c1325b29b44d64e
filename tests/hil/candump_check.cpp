// tandem-candump-check: checks a `candump -L` capture of the controller and the drives without
// using the project's CANopen code (an independent decoder, written from CiA 301/402 directly).
//
//   tandem-candump-check FILE [--nodes 1,2,3,4] [--period-ms 5] [--expect-syncs N]
//                        [--sync-tolerance 0.1] [--expect-count-tolerance 0.1]
// Checks: SYNC (0x080, DLC 0) count and period (median within tolerance of the period, count
// within --expect-count-tolerance of --expect-syncs), per node: RPDO1 0x200+n DLC 6, TPDO1 0x180+n DLC 6 whose
// statusword reaches "operation enabled" (sw & 0x6F == 0x27), TPDO2 0x280+n DLC 4, one TPDO1
// per SYNC (+-5 %), heartbeats 0x700+n DLC 1, in state operational (0x05) while running, with a period
// of 10 ms +-50 % (median), the master heartbeat 0x77F; and from 1 s after the node's first
// "operation enabled" TPDO1 (past the enable transient; a fixed point, not the capture's middle,
// which moves with the guest's start-up time) to 0.1 s before the capture ends, the TPDO1
// velocity follows the RPDO1 target (|error| < 0.5 rad/s in mrad/s units, 95 %: the
// drive emulator's 30 ms velocity lag at the ~8 rad/s^2 a ramped push asks for is ~0.3 rad/s).
// With --min-target-mradps M (check motion): per node the largest |RPDO1 target| is at least M,
// at least 200 of the follow samples (1 s of SYNCs) have |target| >= M, and the largest |TPDO1 velocity|
// reaches 80 % of the largest |target| (the wheels really turned, not just zeros compared).
// With --fault-tick N --silent-node K [--silent-kind any|heartbeat]: the time from node K's last
// frame (TPDO1/2 or heartbeat; only heartbeats with `heartbeat`) to
// the controller's SYNC number N+1 (the one its 0-based tick N sent, one SYNC per tick) must be
// at most --max-latency-ms (check stop_latency): how long the controller took to react.
// Prints one `check NAME PASS|FAIL detail` line each and `candump-check PASS|FAIL` last.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Frame {
  double t = 0;
  std::uint32_t id = 0;
  bool eff = false;
  std::vector<std::uint8_t> data;
};

bool parse_line(const std::string& line, Frame& f) {
  // (1436509052.249713) vcan0 181#270F00000000
  const auto lp = line.find('('), rp = line.find(')');
  const auto hash = line.find('#');
  if (lp == std::string::npos || rp == std::string::npos || hash == std::string::npos) return false;
  f.t = std::strtod(line.c_str() + lp + 1, nullptr);
  const auto sp = line.rfind(' ', hash);
  if (sp == std::string::npos) return false;
  const std::string id = line.substr(sp + 1, hash - sp - 1);
  f.eff = id.size() == 8;
  f.id = static_cast<std::uint32_t>(std::strtoul(id.c_str(), nullptr, 16));
  f.data.clear();
  std::string d = line.substr(hash + 1);
  while (!d.empty() && (d.back() == '\r' || d.back() == '\n' || d.back() == ' ')) d.pop_back();
  if (!d.empty() && d[0] == 'R') return true;  // remote frame
  for (std::size_t i = 0; i + 1 < d.size(); i += 2) {
    f.data.push_back(static_cast<std::uint8_t>(std::strtoul(d.substr(i, 2).c_str(), nullptr, 16)));
  }
  return true;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

int i32(const std::vector<std::uint8_t>& d, std::size_t at) {
  const std::uint32_t u = static_cast<std::uint32_t>(d[at]) | (static_cast<std::uint32_t>(d[at + 1]) << 8) |
                          (static_cast<std::uint32_t>(d[at + 2]) << 16) |
                          (static_cast<std::uint32_t>(d[at + 3]) << 24);
  return static_cast<int>(u);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: tandem-candump-check FILE [--nodes 1,2,3,4] [--period-ms 5] "
                         "[--expect-syncs N] [--sync-tolerance 0.1]\n");
    return 2;
  }
  std::vector<int> nodes{1, 2, 3, 4};
  double period_ms = 5.0, tol = 0.1, count_tol = 0.1;
  long expect_syncs = -1, fault_tick = -1, silent_node = -1, min_target_mradps = -1;
  double max_latency_ms = 0;
  bool heartbeat_only = false;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--nodes") {
      nodes.clear();
      std::stringstream ss(v);
      std::string s;
      while (std::getline(ss, s, ',')) nodes.push_back(std::atoi(s.c_str()));
    } else if (k == "--period-ms") period_ms = std::atof(v.c_str());
    else if (k == "--expect-syncs") expect_syncs = std::atol(v.c_str());
    else if (k == "--sync-tolerance") tol = std::atof(v.c_str());
    else if (k == "--expect-count-tolerance") count_tol = std::atof(v.c_str());
    else if (k == "--min-target-mradps") min_target_mradps = std::atol(v.c_str());
    else if (k == "--fault-tick") fault_tick = std::atol(v.c_str());
    else if (k == "--silent-node") silent_node = std::atol(v.c_str());
    else if (k == "--max-latency-ms") max_latency_ms = std::atof(v.c_str());
    else if (k == "--silent-kind" && (v == "any" || v == "heartbeat")) heartbeat_only = v == "heartbeat";
    else {
      std::fprintf(stderr, "tandem-candump-check: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  std::ifstream in(argv[1]);
  if (!in) {
    std::fprintf(stderr, "tandem-candump-check: %s: cannot open\n", argv[1]);
    return 2;
  }
  std::vector<Frame> frames;
  std::string line;
  long unparsed = 0;
  while (std::getline(in, line)) {
    Frame f;
    if (parse_line(line, f)) frames.push_back(f);
    else if (!line.empty()) ++unparsed;
  }
  bool all = true;
  auto check = [&](const char* name, bool ok, const std::string& detail) {
    std::printf("check %s %s %s\n", name, ok ? "PASS" : "FAIL", detail.c_str());
    all = all && ok;
  };
  char b[256];

  std::vector<double> sync_t;
  for (const Frame& f : frames) {
    if (!f.eff && f.id == 0x080 && f.data.empty()) sync_t.push_back(f.t);
  }
  std::vector<double> dt;
  for (std::size_t i = 1; i < sync_t.size(); ++i) dt.push_back((sync_t[i] - sync_t[i - 1]) * 1e3);
  const double med = median(dt);
  std::snprintf(b, sizeof(b), "count=%zu median_ms=%.3f p99_ms=%.3f max_ms=%.3f frames=%zu unparsed=%ld",
                sync_t.size(), med, quantile(dt, 0.99), dt.empty() ? 0.0 : *std::max_element(dt.begin(), dt.end()),
                frames.size(), unparsed);
  check("sync_period", sync_t.size() > 10 && std::fabs(med - period_ms) <= tol * period_ms, b);
  if (expect_syncs >= 0) {
    const double e = static_cast<double>(expect_syncs);
    std::snprintf(b, sizeof(b), "count=%zu expected=%ld", sync_t.size(), expect_syncs);
    check("sync_count", std::fabs(static_cast<double>(sync_t.size()) - e) <= count_tol * e + 1.0, b);
  }
  if (fault_tick >= 0 || silent_node >= 0) {
    double last = -1;
    const auto k = static_cast<std::uint32_t>(silent_node);
    for (const Frame& f : frames) {
      if (f.eff) continue;
      if (f.id == 0x700 + k || (!heartbeat_only && (f.id == 0x180 + k || f.id == 0x280 + k))) last = f.t;
    }
    const bool have = fault_tick >= 0 && static_cast<std::size_t>(fault_tick) < sync_t.size() &&
                      last >= 0;
    const double ms = have ? (sync_t[static_cast<std::size_t>(fault_tick)] - last) * 1e3 : -1.0;
    std::snprintf(b, sizeof(b), "node=%ld fault_tick=%ld latency_ms=%.1f limit_ms=%.1f", silent_node,
                  fault_tick, ms, max_latency_ms);
    check("stop_latency", have && ms >= 0 && ms <= max_latency_ms, b);
  }
  const double t_end = frames.empty() ? 0 : frames.back().t;

  std::vector<double> mhb;
  for (const Frame& f : frames) {
    if (!f.eff && f.id == 0x77F && f.data.size() == 1) mhb.push_back(f.t);
  }
  std::vector<double> mhb_dt;
  for (std::size_t i = 1; i < mhb.size(); ++i) mhb_dt.push_back((mhb[i] - mhb[i - 1]) * 1e3);
  std::snprintf(b, sizeof(b), "count=%zu median_ms=%.2f", mhb.size(), median(mhb_dt));
  check("master_heartbeat", mhb.size() > 5 && std::fabs(median(mhb_dt) - 10.0) <= 5.0, b);

  for (int n : nodes) {
    long rpdo = 0, tpdo1 = 0, tpdo2 = 0, bad_len = 0, follow = 0, follow_bad = 0, max_target = 0;
    long moving = 0, max_actual = 0;
    bool enabled = false;
    double t_enabled = 0;
    std::vector<double> hb;
    int hb_state = -1;
    long hb_operational = 0;
    int target = 0;
    bool have_target = false;
    const std::uint32_t un = static_cast<std::uint32_t>(n);
    for (const Frame& f : frames) {
      if (f.eff) continue;
      if (f.id == 0x200 + un) {
        ++rpdo;
        if (f.data.size() != 6) { ++bad_len; continue; }
        target = i32(f.data, 2);
        have_target = true;
        max_target = std::max(max_target, static_cast<long>(std::abs(target)));
      } else if (f.id == 0x180 + un) {
        ++tpdo1;
        if (f.data.size() != 6) { ++bad_len; continue; }
        const unsigned sw = static_cast<unsigned>(f.data[0] | (f.data[1] << 8));
        if ((sw & 0x6F) == 0x27 && !enabled) {
          enabled = true;
          t_enabled = f.t;
        }
        max_actual = std::max(max_actual, static_cast<long>(std::abs(i32(f.data, 2))));
        if (f.t > t_enabled + 1.0 && f.t < t_end - 0.1 && have_target && (sw & 0x6F) == 0x27) {
          ++follow;
          if (std::abs(i32(f.data, 2) - target) > 500) ++follow_bad;
          if (min_target_mradps >= 0 && std::abs(target) >= min_target_mradps) ++moving;
        }
      } else if (f.id == 0x280 + un) {
        ++tpdo2;
        if (f.data.size() != 4) ++bad_len;
      } else if (f.id == 0x700 + un && f.data.size() == 1) {
        hb.push_back(f.t);
        hb_state = f.data[0];
        if (f.data[0] == 0x05) ++hb_operational;
      }
    }
    std::vector<double> hdt;
    for (std::size_t i = 1; i < hb.size(); ++i) hdt.push_back((hb[i] - hb[i - 1]) * 1e3);
    const double s = static_cast<double>(sync_t.size());
    std::snprintf(b, sizeof(b), "node=%d rpdo=%ld tpdo1=%ld tpdo2=%ld syncs=%zu bad_len=%ld enabled=%d",
                  n, rpdo, tpdo1, tpdo2, sync_t.size(), bad_len, enabled ? 1 : 0);
    check("pdo", bad_len == 0 && enabled && std::fabs(static_cast<double>(tpdo1) - s) <= 0.05 * s &&
                     std::fabs(static_cast<double>(tpdo2) - s) <= 0.05 * s &&
                     std::fabs(static_cast<double>(rpdo) - s) <= 0.05 * s,
          b);
    std::snprintf(b, sizeof(b), "node=%d count=%zu operational=%ld median_ms=%.2f last_state=0x%02X", n,
                  hb.size(), hb_operational, median(hdt), hb_state < 0 ? 0 : hb_state);
    check("drive_heartbeat", hb_operational > 5 && std::fabs(median(hdt) - 10.0) <= 5.0, b);
    std::snprintf(b, sizeof(b), "node=%d samples=%ld over_0.5radps=%ld max_target_mradps=%ld", n,
                  follow, follow_bad, max_target);
    check("follow", follow > 50 && static_cast<double>(follow_bad) <= 0.05 * static_cast<double>(follow), b);
    if (min_target_mradps >= 0) {
      std::snprintf(b, sizeof(b),
                    "node=%d max_target_mradps=%ld max_actual_mradps=%ld moving_samples=%ld min_target_mradps=%ld",
                    n, max_target, max_actual, moving, min_target_mradps);
      check("motion", max_target >= min_target_mradps && moving >= 200 &&
                          static_cast<double>(max_actual) >= 0.8 * static_cast<double>(max_target),
            b);
    }
  }
  std::printf("candump-check %s\n", all ? "PASS" : "FAIL");
  return all ? 0 : 1;
}
