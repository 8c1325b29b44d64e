#pragma once
#include <string>
#include <vector>

#include "app/config.hpp"

namespace tandem::app {

struct RealtimeReport {
  std::vector<std::string> applied;  // e.g. "SCHED_FIFO priority 80"
  std::vector<std::string> failed;   // e.g. "mlockall: Operation not permitted"
  // False only when policy is `required` and something failed: the caller must not start.
  bool ok = true;
};

// Applies the loop's real-time settings to the calling thread (call it from the loop thread,
// before the first tick). Each failure is reported once; under best_effort the run goes on.
RealtimeReport apply_realtime(const LoopConfig& cfg);

}  // namespace tandem::app
