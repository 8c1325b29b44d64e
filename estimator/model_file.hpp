#pragma once
// The model file (.tdm): float weights, scaler and fixed-point parameters in one versioned,
// CRC-protected little-endian binary. Layout field by field: estimator/MODEL_FORMAT.md.
// Start-up code: these functions allocate, never throw for bad input, and report errors as
// "<file>: field '<field>': <what was expected>".
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "estimator/mlp_weights.hpp"
#include "estimator/quant.hpp"

namespace tandem::est {

// 2: int32 hidden activations, int16 input range kInputQMax, power-of-two shifts after layer 0
// (quant.hpp). Version 1 files are rejected with a message naming the conversion.
inline constexpr std::uint32_t kModelVersion = 2;
inline constexpr char kModelMagic[4] = {'T', 'D', 'M', 'M'};

struct ModelFile {
  MlpWeights weights;
  QuantParams quant;
};

struct ModelLoad {
  std::optional<ModelFile> model;  // set on success
  std::string error;               // set on failure
  explicit operator bool() const { return model.has_value(); }
};

// IEEE 802.3 CRC-32 (zlib's crc32()).
std::uint32_t crc32(std::span<const std::uint8_t> bytes);

// Byte count of a version-2 file (the same layout as version 1) of the paper's shape.
std::size_t model_file_size();

// `name` only labels error messages.
ModelLoad parse_model(std::span<const std::uint8_t> bytes, std::string_view name);
ModelLoad load_model(const std::string& path);
// A version-1 or -2 file with its fixed-point part re-derived by quantize_from_peaks() from
// the calibration peaks its quant fields record (the float part unchanged, bit for bit);
// `peaks` (optional) receives them. Tooling (tandem-lab requant), not the runtime loader.
ModelLoad load_model_requantized(const std::string& path, CalibrationPeaks* peaks = nullptr);

// "" when every value load_model() would check is acceptable, else "field '...': ...".
std::string validate_model(const ModelFile& m);
// Refuses invalid models (same checks as the loader); throws nothing.
std::vector<std::uint8_t> serialize_model(const ModelFile& m);  // precondition: valid
std::string save_model(const std::string& path, const ModelFile& m);  // "" or the error

}  // namespace tandem::est
