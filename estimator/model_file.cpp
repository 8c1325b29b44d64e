#include "estimator/model_file.hpp"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>

#include "estimator/scaler.hpp"

namespace tandem::est {
namespace {

constexpr int kLayers = MlpWeights::kLayers;
constexpr auto kSizes = MlpWeights::kSizes;
constexpr std::size_t kHeaderBytes = 16 + 4 * (kLayers + 1);  // up to the activation field
constexpr std::size_t kMaxReadBytes = 64u << 20;                // refuse to slurp huge files

std::string layer_name(int l, const char* what) {
  return "layer[" + std::to_string(l) + "]." + what;
}
std::string indexed(const std::string& base, int i) { return base + "[" + std::to_string(i) + "]"; }

class Writer {
 public:
  void u32(std::uint32_t v) {
    for (int k = 0; k < 4; ++k) bytes.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
  }
  void f32(float v) {
    std::uint32_t u;
    std::memcpy(&u, &v, 4);
    u32(u);
  }
  std::vector<std::uint8_t> bytes;
};

// Reads are bounds-checked by the caller (the file size is validated before the payload).
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> b) : b_(b) {}
  std::uint32_t u32_at(std::size_t off) const {
    std::uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v |= static_cast<std::uint32_t>(b_[off + k]) << (8 * k);
    return v;
  }
  std::uint32_t u32() {
    const std::uint32_t v = u32_at(pos_);
    pos_ += 4;
    return v;
  }
  float f32() {
    const std::uint32_t u = u32();
    float v;
    std::memcpy(&v, &u, 4);
    return v;
  }
  void seek(std::size_t off) { pos_ = off; }

 private:
  std::span<const std::uint8_t> b_;
  std::size_t pos_ = 0;
};

std::string first_non_finite(const std::vector<float>& v, const std::string& base, int row_len) {
  for (std::size_t k = 0; k < v.size(); ++k)
    if (!std::isfinite(v[k])) {
      const int i = static_cast<int>(k);
      return row_len > 0 ? indexed(indexed(base, i / row_len), i % row_len) : indexed(base, i);
    }
  return {};
}

std::array<std::uint32_t, 256> crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[n] = c;
  }
  return t;
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
  static const std::array<std::uint32_t, 256> table = crc_table();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::uint8_t b : bytes) c = table[(c ^ b) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::size_t model_file_size() {
  std::size_t floats = 2 * kChannels + 1 + kHiddenLayers;  // scaler, quant scales
  for (int l = 0; l < kLayers; ++l) {
    const auto out = static_cast<std::size_t>(kSizes[l + 1]);
    floats += out * static_cast<std::size_t>(kSizes[l]) + 2 * out;  // weight, bias, scale
  }
  return kHeaderBytes + 4 /* activation */ + 4 * floats + 4 /* crc32 */;
}

std::string validate_model(const ModelFile& m) {
  const MlpWeights& w = m.weights;
  if (w.activation != Activation::relu && w.activation != Activation::tanh)
    return "field 'activation': expected 0 (relu) or 1 (tanh), got " +
           std::to_string(static_cast<int>(w.activation));
  for (int c = 0; c < kChannels; ++c) {
    if (!std::isfinite(w.scaler.mean[c]))
      return "field '" + indexed("scaler.mean", c) + "': non-finite value";
    if (!std::isfinite(w.scaler.std[c])) return "field '" + indexed("scaler.std", c) + "': non-finite value";
    if (!(w.scaler.std[c] > 0.0f))
      return "field '" + indexed("scaler.std", c) + "': expected > 0, got " +
             std::to_string(w.scaler.std[c]);
  }
  for (int l = 0; l < kLayers; ++l) {
    const auto out = static_cast<std::size_t>(kSizes[l + 1]);
    if (w.w[l].size() != out * static_cast<std::size_t>(kSizes[l]) || w.b[l].size() != out)
      break;  // check_quant() names the field with the wrong size
    std::string bad = first_non_finite(w.w[l], layer_name(l, "weight"), kSizes[l]);
    if (bad.empty()) bad = first_non_finite(w.b[l], layer_name(l, "bias"), 0);
    if (!bad.empty()) return "field '" + bad + "': non-finite value";
  }
  return check_quant(w, m.quant);
}

std::vector<std::uint8_t> serialize_model(const ModelFile& m) {
  Writer out;
  out.bytes.reserve(model_file_size());
  for (char ch : kModelMagic) out.bytes.push_back(static_cast<std::uint8_t>(ch));
  out.u32(kModelVersion);
  out.u32(static_cast<std::uint32_t>(model_file_size()));
  out.u32(kLayers);
  for (int s : kSizes) out.u32(static_cast<std::uint32_t>(s));
  out.u32(static_cast<std::uint32_t>(m.weights.activation));
  for (float v : m.weights.scaler.mean) out.f32(v);
  for (float v : m.weights.scaler.std) out.f32(v);
  out.f32(m.quant.input_scale);
  for (float v : m.quant.hidden_scale) out.f32(v);
  for (int l = 0; l < kLayers; ++l) {
    for (float v : m.weights.w[l]) out.f32(v);
    for (float v : m.weights.b[l]) out.f32(v);
    for (float v : m.quant.weight_scale[l]) out.f32(v);
  }
  out.u32(crc32(out.bytes));
  return std::move(out.bytes);
}

namespace {

// `requant`: also accept version 1 and return the file unchecked by check_quant(), with the
// calibration peaks its quant fields record (see load_model_requantized()).
ModelLoad parse_impl(std::span<const std::uint8_t> bytes, std::string_view name, bool requant,
                     CalibrationPeaks* peaks) {
  const std::string prefix = std::string(name) + ": ";
  const auto fail = [&](const std::string& what) { return ModelLoad{std::nullopt, prefix + what}; };
  const std::size_t n = bytes.size();
  const auto truncated = [&](const char* field, std::size_t off) {
    return fail("field '" + std::string(field) + "': file ends after " + std::to_string(n) +
                " bytes, before this field at offset " + std::to_string(off) + " (truncated)");
  };
  Reader r(bytes);
  if (n < 4) return truncated("magic", 0);
  if (std::memcmp(bytes.data(), kModelMagic, 4) != 0) {
    char got[16];
    std::snprintf(got, sizeof got, "%02x %02x %02x %02x", bytes[0], bytes[1], bytes[2], bytes[3]);
    return fail("field 'magic': expected \"TDMM\" (54 44 4d 4d), got " + std::string(got) +
                " (not a tandem model file)");
  }
  if (n < 8) return truncated("version", 4);
  const std::uint32_t version = r.u32_at(4);
  if (version == 1 && !requant)
    return fail("field 'version': expected " + std::to_string(kModelVersion) +
                ", got 1 (int16 hidden activations, which saturate on real motion; re-quantize "
                "the float weights with `tandem-lab requant`)");
  if (version != kModelVersion && !(requant && version == 1))
    return fail("field 'version': expected " + std::to_string(kModelVersion) + ", got " +
                std::to_string(r.u32_at(4)));
  if (n < 12) return truncated("file_size", 8);
  const std::uint32_t declared = r.u32_at(8);
  if (declared != n)
    return fail("field 'file_size': header says " + std::to_string(declared) +
                " bytes, file has " + std::to_string(n) +
                (n < declared ? " (truncated)" : " (trailing or missing data)"));
  if (n < 16) return truncated("layer_count", 12);
  if (r.u32_at(12) != kLayers)
    return fail("field 'layer_count': expected " + std::to_string(kLayers) + ", got " +
                std::to_string(r.u32_at(12)));
  for (int l = 0; l <= kLayers; ++l) {
    const std::size_t off = 16 + 4 * static_cast<std::size_t>(l);
    const std::string field = indexed("layer_size", l);
    if (n < off + 4) return truncated(field.c_str(), off);
    if (r.u32_at(off) != static_cast<std::uint32_t>(kSizes[l]))
      return fail("field '" + field + "': expected " + std::to_string(kSizes[l]) +
                  " (network 900-100-100-100-6), got " + std::to_string(r.u32_at(off)));
  }
  if (declared != model_file_size())
    return fail("field 'file_size': expected " + std::to_string(model_file_size()) +
                " bytes for this shape, got " + std::to_string(declared));
  const std::uint32_t stored = r.u32_at(n - 4);
  const std::uint32_t computed = crc32(bytes.first(n - 4));
  if (stored != computed) {
    char msg[96];
    std::snprintf(msg, sizeof msg, "stored 0x%08x, computed 0x%08x (corrupted file)", stored, computed);
    return fail("field 'crc32': " + std::string(msg));
  }

  ModelFile m;
  r.seek(kHeaderBytes);
  const std::uint32_t act = r.u32();
  if (act > static_cast<std::uint32_t>(Activation::tanh))
    return fail("field 'activation': expected 0 (relu) or 1 (tanh), got " + std::to_string(act));
  m.weights.activation = static_cast<Activation>(act);
  for (float& v : m.weights.scaler.mean) v = r.f32();
  for (float& v : m.weights.scaler.std) v = r.f32();
  m.quant.input_scale = r.f32();
  for (float& v : m.quant.hidden_scale) v = r.f32();
  for (int l = 0; l < kLayers; ++l) {
    const auto out = static_cast<std::size_t>(kSizes[l + 1]);
    m.weights.w[l].resize(out * static_cast<std::size_t>(kSizes[l]));
    m.weights.b[l].resize(out);
    m.quant.weight_scale[l].resize(out);
    for (float& v : m.weights.w[l]) v = r.f32();
    for (float& v : m.weights.b[l]) v = r.f32();
    for (float& v : m.quant.weight_scale[l]) v = r.f32();
  }
  if (requant) {
    // The calibration pass's peaks, undoing the headroom each version put on them.
    const bool v1 = version == 1;
    const double z = static_cast<double>(m.quant.input_scale) *
                     (v1 ? 8191.0 / 1.25 : static_cast<double>(kInputQMax) / kInputHeadroom);
    peaks->z_peak = z;
    peaks->layer_peak[kLayers - 1] = z;
    for (int l = 0; l < kHiddenLayers; ++l)
      peaks->layer_peak[l] = static_cast<double>(m.quant.hidden_scale[l]) *
                             (v1 ? 32767.0 / 2.0 : static_cast<double>(kHiddenQMax) / kHiddenHeadroom);
    m.quant = quantize_from_peaks(m.weights, *peaks);
  }
  if (std::string err = validate_model(m); !err.empty()) return fail(err);
  return ModelLoad{std::move(m), {}};
}

}  // namespace

ModelLoad parse_model(std::span<const std::uint8_t> bytes, std::string_view name) {
  return parse_impl(bytes, name, false, nullptr);
}

namespace {
std::optional<std::vector<std::uint8_t>> read_bytes(const std::string& path, std::string& error) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    error = path + ": cannot open: " + std::strerror(errno);
    return std::nullopt;
  }
  f.seekg(0, std::ios::end);
  const std::streamoff len = f.tellg();
  if (len < 0 || static_cast<std::size_t>(len) > kMaxReadBytes) {
    error = path + ": field 'file_size': file has " + std::to_string(len) + " bytes, a model has " +
            std::to_string(model_file_size());
    return std::nullopt;
  }
  f.seekg(0);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(len));
  f.read(reinterpret_cast<char*>(bytes.data()), len);
  if (!f) {
    error = path + ": read error after " + std::to_string(f.gcount()) + " bytes";
    return std::nullopt;
  }
  return bytes;
}
}  // namespace

ModelLoad load_model(const std::string& path) {
  std::string error;
  const auto bytes = read_bytes(path, error);
  if (!bytes) return ModelLoad{std::nullopt, error};
  return parse_model(*bytes, path);
}

ModelLoad load_model_requantized(const std::string& path, CalibrationPeaks* peaks) {
  std::string error;
  const auto bytes = read_bytes(path, error);
  if (!bytes) return ModelLoad{std::nullopt, error};
  CalibrationPeaks local;
  return parse_impl(*bytes, path, true, peaks != nullptr ? peaks : &local);
}

std::string save_model(const std::string& path, const ModelFile& m) {
  if (std::string err = validate_model(m); !err.empty()) return path + ": not written: " + err;
  const std::vector<std::uint8_t> bytes = serialize_model(m);
  // Write-then-rename: a crash mid-write never leaves a half model under the real name.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return tmp + ": cannot create: " + std::strerror(errno);
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    f.flush();
    if (!f) return tmp + ": write error";
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    return path + ": cannot rename from " + tmp + ": " + std::strerror(errno);
  return {};
}

}  // namespace tandem::est
