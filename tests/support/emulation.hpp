#pragma once
// Under qemu-user (how the aarch64 build's tests run on the x86 CI host) every float
// instruction is a software helper, about 400x slower than native: 10,000 float rollouts take
// well over ctest's timeout. Tests shorten their longest loops there and say so; on the host
// and on real aarch64 hardware they run in full.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

namespace tandem::testing {

// TANDEM_EMULATED=1 forces it, =0 disables it. Without the variable an aarch64 (or any
// non-x86) binary that reads an x86 /proc/cpuinfo (qemu-user passes the host's through) is
// taken to be emulated.
inline bool emulated() {
  if (const char* e = std::getenv("TANDEM_EMULATED")) return std::strcmp(e, "0") != 0;
#if defined(__x86_64__) || defined(__i386__)
  return false;
#else
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line))
    if (line.rfind("vendor_id", 0) == 0) return true;
  return false;
#endif
}

// `full` natively, `reduced` under emulation (printed so a log shows which one ran).
inline int scaled(int full, int reduced, const char* what) {
  if (!emulated()) return full;
  std::printf("  emulated target: %s %d instead of %d\n", what, reduced, full);
  return reduced;
}

}  // namespace tandem::testing
