// libFuzzer: the firmware's YAML config loader (app/config.hpp) on arbitrary text. Never
// crashes or throws (yaml-cpp exceptions must be caught inside), every error names the file,
// and a config that loads passes the cross-field checks again unchanged.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "app/config.hpp"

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
