#pragma once
// Which robot backends this binary contains. The production firmware (`tandem`,
// app/main_tandem.cpp) registers the real one only (socketcan), so it links no simulation code;
// `tandem-sim` (app/sim/) is the same firmware with the simulated robot registered too. A config
// naming a backend the binary lacks is refused when it is loaded, with a message that names the
// binary that has it. Registration happens in main() (or a test's set-up) before any config is
// loaded; after that the table is only read.
#include <memory>
#include <string>
#include <vector>

#include "app/config.hpp"

namespace tandem::app {

class RobotBackend;

struct BackendEntry {
  Backend kind = Backend::socketcan;
  // nullptr with `error` (naming c.source and the key) when the backend cannot be built.
  std::unique_ptr<RobotBackend> (*make)(const Config& c, bool realtime,
                                        std::string& error) = nullptr;
  // What only the backend can judge (the simulated task's name), added to the config loader's
  // errors; may be nullptr.
  void (*check)(const Config& c, std::vector<std::string>& errors) = nullptr;
};

// Registering a kind again replaces its entry.
void register_backend(const BackendEntry& entry);
// nullptr when this binary does not contain `kind`.
const BackendEntry* find_backend(Backend kind);
// "<source>: 'backend': ..." for a backend this binary does not contain.
std::string missing_backend_error(const Config& c);

}  // namespace tandem::app
