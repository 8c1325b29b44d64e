// libFuzzer: the model-file loader (estimator/model_file.hpp) on arbitrary bytes. A file that
// loads must validate, and serialising it must give back exactly the input (the format has no
// padding or optional parts, so parse is injective). Each input is tried twice: as it is (the
// CRC check) and with its trailing CRC recomputed, so that mutations reach the field checks
// behind the CRC. The seed is a reference model written by tandem-fuzz-seeds.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <vector>

#include "estimator/model_file.hpp"

namespace {
int check(const std::uint8_t* data, std::size_t size) {
  using namespace tandem::est;
  const ModelLoad m = parse_model(std::span<const std::uint8_t>(data, size), "fuzz.tdm");
  if (!m) {
    if (m.error.rfind("fuzz.tdm", 0) != 0) std::abort();  // errors name the file
    return 0;
  }
  if (!validate_model(*m.model).empty()) std::abort();
  const std::vector<std::uint8_t> again = serialize_model(*m.model);
  if (again.size() != size || std::memcmp(again.data(), data, size) != 0) std::abort();
  return 0;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check(data, size);
  if (size < 8) return 0;
  std::vector<std::uint8_t> fixed(data, data + size);
  const std::uint32_t crc = tandem::est::crc32(std::span<const std::uint8_t>(fixed.data(), size - 4));
  for (int i = 0; i < 4; ++i) fixed[size - 4 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(crc >> (8 * i));
  return check(fixed.data(), size);
}
