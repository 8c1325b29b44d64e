// libFuzzer: the firmware's YAML config loader (app/config.hpp) on arbitrary text. Never
// crashes or throws (yaml-cpp exceptions must be caught inside), every error names the file,
// and a config that loads passes the cross-field checks again unchanged.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "app/backend_registry.hpp"
#include "app/config.hpp"

namespace {
// Both backends "present" (never built here), so that configs of either kind can load and the
// loader's checks past the backend are reached; the sim's task check lives with the simulation.
std::unique_ptr<tandem::app::RobotBackend> no_backend(const tandem::app::Config&, bool,
                                                      std::string&) {
  return nullptr;
}
const bool kRegistered =
    (tandem::app::register_backend({tandem::app::Backend::sim, no_backend, nullptr}),
     tandem::app::register_backend({tandem::app::Backend::socketcan, no_backend, nullptr}), true);
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tandem::app;
  const std::string text(reinterpret_cast<const char*>(data), size);
  const ConfigResult r = load_config_string(text, "fuzz.yaml");
  for (const std::string& e : r.errors) {
    if (e.rfind("fuzz.yaml", 0) != 0) std::abort();
  }
  if (r.ok()) {
    std::vector<std::string> errors;
    validate_cross_fields(r.config, errors);
    if (!errors.empty()) std::abort();
  }
  return 0;
}
