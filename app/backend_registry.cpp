#include "app/backend_registry.hpp"

#include <array>

#include "app/backend.hpp"

namespace tandem::app {
namespace {

constexpr std::size_t kKinds = 2;  // Backend::sim, Backend::socketcan
std::array<BackendEntry, kKinds> g_entries{};
std::array<bool, kKinds> g_present{};

}  // namespace

void register_backend(const BackendEntry& entry) {
  const auto k = static_cast<std::size_t>(entry.kind);
  g_entries[k] = entry;
  g_present[k] = entry.make != nullptr;
}

const BackendEntry* find_backend(Backend kind) {
  const auto k = static_cast<std::size_t>(kind);
  return k < kKinds && g_present[k] ? &g_entries[k] : nullptr;
}

std::string missing_backend_error(const Config& c) {
  const std::string head =
      c.source + ": 'backend': " + to_string(c.backend) + " is not in this binary";
  if (c.backend == Backend::sim) {
    return head +
           " (the production firmware contains the real backends only); the simulated "
           "robot runs in tandem-sim, the same firmware linked with the simulation";
  }
  return head + ", expected a backend it contains";
}

std::unique_ptr<RobotBackend> make_backend(const Config& c, bool realtime, std::string& error) {
  const BackendEntry* b = find_backend(c.backend);
  if (b == nullptr) {
    error = missing_backend_error(c);
    return nullptr;
  }
  return b->make(c, realtime, error);
}

}  // namespace tandem::app
