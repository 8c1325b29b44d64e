#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include "estimator/model_file.hpp"
#include "estimator/reference_model.hpp"

namespace tandem::est {
namespace {

constexpr const char* kName = "model.tdm";
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// Offsets written out from MODEL_FORMAT.md, independently of the writer, so the test also
// checks that the document and the code agree.
constexpr std::size_t kOffMagic = 0, kOffVersion = 4, kOffFileSize = 8, kOffLayerCount = 12;
constexpr std::size_t kOffLayerSize0 = 16, kOffActivation = 36, kOffMean = 40, kOffStd = 64;
constexpr std::size_t kOffInputScale = 88, kOffHiddenScale = 92, kOffLayer0 = 104;
std::size_t layer_offset(int l) {
  std::size_t off = kOffLayer0;
  for (int k = 0; k < l; ++k) {
    const std::size_t in = MlpWeights::kSizes[k], out = MlpWeights::kSizes[k + 1];
    off += 4 * (in * out + 2 * out);
  }
  return off;
}
std::size_t weight_offset(int l, int o, int i) {
  return layer_offset(l) + 4 * (static_cast<std::size_t>(o) * MlpWeights::kSizes[l] + i);
}
std::size_t bias_offset(int l, int o) {
  const std::size_t in = MlpWeights::kSizes[l], out = MlpWeights::kSizes[l + 1];
  return layer_offset(l) + 4 * (in * out + o);
}
std::size_t weight_scale_offset(int l, int o) {
  const std::size_t in = MlpWeights::kSizes[l], out = MlpWeights::kSizes[l + 1];
  return layer_offset(l) + 4 * (in * out + out + o);
}

void put_u32(std::vector<std::uint8_t>& b, std::size_t off, std::uint32_t v) {
  ASSERT_LE(off + 4, b.size());
  for (int k = 0; k < 4; ++k) b.at(off + k) = static_cast<std::uint8_t>(v >> (8 * k));
}
std::uint32_t get_u32(const std::vector<std::uint8_t>& b, std::size_t off) {
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v |= static_cast<std::uint32_t>(b[off + k]) << (8 * k);
  return v;
}
void put_f32(std::vector<std::uint8_t>& b, std::size_t off, float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  put_u32(b, off, u);
}
void fix_crc(std::vector<std::uint8_t>& b) {
  put_u32(b, b.size() - 4, crc32(std::span<const std::uint8_t>(b).first(b.size() - 4)));
}

const ModelFile& relu_model() {
  static const ModelFile m = make_reference_model({.seed = 11, .activation = Activation::relu});
  return m;
}
const ModelFile& tanh_model() {
  static const ModelFile m = make_reference_model({.seed = 12, .activation = Activation::tanh});
  return m;
}

void expect_same(const ModelFile& a, const ModelFile& b) {
  EXPECT_EQ(a.weights.activation, b.weights.activation);
  EXPECT_EQ(a.weights.scaler.mean, b.weights.scaler.mean);
  EXPECT_EQ(a.weights.scaler.std, b.weights.scaler.std);
  EXPECT_EQ(a.quant.input_scale, b.quant.input_scale);
  EXPECT_EQ(a.quant.hidden_scale, b.quant.hidden_scale);
  for (int l = 0; l < MlpWeights::kLayers; ++l) {
    EXPECT_EQ(a.weights.w[l], b.weights.w[l]) << l;
    EXPECT_EQ(a.weights.b[l], b.weights.b[l]) << l;
    EXPECT_EQ(a.quant.weight_scale[l], b.quant.weight_scale[l]) << l;
  }
}

std::string parse_error(const std::vector<std::uint8_t>& b) {
  const ModelLoad r = parse_model(b, kName);
  EXPECT_FALSE(r.model.has_value());
  return r.error;
}

TEST(ModelFile, Crc32MatchesTheStandardCheckValue) {
  const char* s = "123456789";
  EXPECT_EQ(crc32({reinterpret_cast<const std::uint8_t*>(s), 9}), 0xCBF43926u);
  EXPECT_EQ(crc32({}), 0u);
}

TEST(ModelFile, LayoutMatchesTheDocument) {
  const std::vector<std::uint8_t> b = serialize_model(relu_model());
  ASSERT_EQ(b.size(), model_file_size());
  EXPECT_EQ(b.size(), layer_offset(MlpWeights::kLayers) + 4);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "TDMM");
  EXPECT_EQ(get_u32(b, kOffVersion), 2u);
  EXPECT_EQ(get_u32(b, kOffFileSize), b.size());
  EXPECT_EQ(get_u32(b, kOffLayerCount), 4u);
  for (int l = 0; l <= 4; ++l) EXPECT_EQ(get_u32(b, kOffLayerSize0 + 4 * l), static_cast<std::uint32_t>(MlpWeights::kSizes[l]));
  EXPECT_EQ(get_u32(b, kOffActivation), 0u);
  const auto f32 = [&](std::size_t off) {
    const std::uint32_t u = get_u32(b, off);
    float v;
    std::memcpy(&v, &u, 4);
    return v;
  };
  const ModelFile& m = relu_model();
  EXPECT_EQ(f32(kOffMean + 8), m.weights.scaler.mean[2]);
  EXPECT_EQ(f32(kOffStd + 20), m.weights.scaler.std[5]);
  EXPECT_EQ(f32(kOffInputScale), m.quant.input_scale);
  EXPECT_EQ(f32(kOffHiddenScale + 8), m.quant.hidden_scale[2]);
  EXPECT_EQ(f32(weight_offset(0, 17, 345)), m.weights.w[0][17 * 900 + 345]);
  EXPECT_EQ(f32(bias_offset(2, 17)), m.weights.b[2][17]);
  EXPECT_EQ(f32(weight_scale_offset(3, 5)), m.quant.weight_scale[3][5]);
}

TEST(ModelFile, RoundTripThroughDiskIsBitExact) {
  for (const ModelFile* m : {&relu_model(), &tanh_model()}) {
    const std::string path = testing::TempDir() + "/e1_roundtrip.tdm";
    ASSERT_EQ(save_model(path, *m), "");
    const ModelLoad r = load_model(path);
    ASSERT_TRUE(r) << r.error;
    expect_same(*m, *r.model);
    std::remove(path.c_str());
  }
}

TEST(ModelFile, ReferenceModelIsDeterministic) {
  const ModelFile a = make_reference_model({.seed = 11});
  expect_same(a, relu_model());
  const ModelFile c = make_reference_model({.seed = 99});
  EXPECT_NE(a.weights.w[0], c.weights.w[0]);
  EXPECT_EQ(serialize_model(a), serialize_model(relu_model()));
}

TEST(ModelFile, EveryTruncationIsRejectedAsTruncated) {
  const std::vector<std::uint8_t> full = serialize_model(relu_model());
  for (std::size_t n = 0; n < full.size(); ++n) {
    const ModelLoad r = parse_model(std::span<const std::uint8_t>(full).first(n), kName);
    ASSERT_FALSE(r) << n;
    ASSERT_EQ(r.error.rfind("model.tdm: field '", 0), 0u) << r.error;
    ASSERT_NE(r.error.find("truncated"), std::string::npos) << n << ": " << r.error;
  }
}

TEST(ModelFile, TruncationWithConsistentSizeFieldIsStillRejected) {
  // A writer that stopped early but patched the size field: the shape check catches it.
  const std::vector<std::uint8_t> full = serialize_model(relu_model());
  for (std::size_t n : {std::size_t{36}, std::size_t{40}, std::size_t{1000}, full.size() - 4}) {
    std::vector<std::uint8_t> b(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n));
    put_u32(b, kOffFileSize, static_cast<std::uint32_t>(n));
    EXPECT_EQ(parse_error(b),
              "model.tdm: field 'file_size': expected " + std::to_string(full.size()) +
                  " bytes for this shape, got " + std::to_string(n));
  }
  std::vector<std::uint8_t> longer = full;
  longer.push_back(0);
  EXPECT_NE(parse_error(longer).find("field 'file_size': header says"), std::string::npos);
}

struct Corruption {
  const char* what;
  std::size_t offset;
  bool is_float;
  float f;
  std::uint32_t u;
  bool fix;  // recompute the CRC so the field check itself is reached
  std::string expected;  // exact message after "model.tdm: "
};

void run(const ModelFile& m, const Corruption& c) {
  std::vector<std::uint8_t> b = serialize_model(m);
  if (c.is_float)
    put_f32(b, c.offset, c.f);
  else
    put_u32(b, c.offset, c.u);
  if (c.fix) fix_crc(b);
  const std::string err = parse_error(b);
  EXPECT_EQ(err.substr(0, std::strlen("model.tdm: ")), "model.tdm: ") << c.what;
  EXPECT_EQ(err.substr(std::min(err.size(), std::strlen("model.tdm: "))).substr(0, c.expected.size()),
            c.expected)
      << c.what << ": " << err;
}

TEST(ModelFile, EachCorruptedFieldIsNamed) {
  const std::vector<Corruption> cases = {
      {"magic", kOffMagic, false, 0, 0x4D4D4458u, false,
       "field 'magic': expected \"TDMM\" (54 44 4d 4d), got 58 44 4d 4d"},
      {"version", kOffVersion, false, 0, 3u, false, "field 'version': expected 2, got 3"},
      {"version 1", kOffVersion, false, 0, 1u, true,
       "field 'version': expected 2, got 1 (int16 hidden activations, which saturate on real "
       "motion; re-quantize the float weights with `tandem-lab requant`)"},
      {"layer_count", kOffLayerCount, false, 0, 5u, false, "field 'layer_count': expected 4, got 5"},
      {"layer shape", kOffLayerSize0 + 8, false, 0, 101u, false,
       "field 'layer_size[2]': expected 100 (network 900-100-100-100-6), got 101"},
      {"input size", kOffLayerSize0, false, 0, 600u, false, "field 'layer_size[0]': expected 900"},
      {"activation", kOffActivation, false, 0, 7u, true,
       "field 'activation': expected 0 (relu) or 1 (tanh), got 7"},
      {"crc", weight_offset(1, 3, 4), true, 0.125f, 0, false, "field 'crc32': stored 0x"},
      {"mean NaN", kOffMean + 12, true, kNaN, 0, true, "field 'scaler.mean[3]': non-finite value"},
      {"std zero", kOffStd + 16, true, 0.0f, 0, true, "field 'scaler.std[4]': expected > 0"},
      {"std negative", kOffStd, true, -0.5f, 0, true, "field 'scaler.std[0]': expected > 0"},
      {"std inf", kOffStd + 4, true, kInf, 0, true, "field 'scaler.std[1]': non-finite value"},
      {"input_scale", kOffInputScale, true, 0.0f, 0, true,
       "field 'quant.input_scale': expected a finite value > 0"},
      {"hidden_scale", kOffHiddenScale + 4, true, kNaN, 0, true,
       "field 'quant.hidden_scale[1]': expected a finite value > 0"},
      {"bias NaN", bias_offset(2, 17), true, kNaN, 0, true, "field 'layer[2].bias[17]': non-finite value"},
      {"weight inf", weight_offset(0, 17, 345), true, -kInf, 0, true,
       "field 'layer[0].weight[17][345]': non-finite value"},
      {"weight NaN last layer", weight_offset(3, 5, 99), true, kNaN, 0, true,
       "field 'layer[3].weight[5][99]': non-finite value"},
      {"weight_scale negative", weight_scale_offset(1, 3), true, -1.0f, 0, true,
       "field 'layer[1].weight_scale[3]': expected a finite value > 0"},
      {"weight_scale overflow", weight_scale_offset(0, 40), true, 1e-9f, 0, true,
       "field 'layer[0].weight_scale[40]': too small: worst-case int32 accumulator"},
      {"weight_scale not a shift", weight_scale_offset(2, 7), true, 3e-3f, 0, true,
       "field 'layer[2].weight_scale[7]': expected 2^-s * out_scale / in_scale with s in 0..62"},
  };
  for (const Corruption& c : cases) run(relu_model(), c);
  run(tanh_model(), {"tanh hidden scale", kOffHiddenScale, true, 0.001f, 0, true,
                     "field 'quant.hidden_scale[0]': tanh layers output Q15, expected"});
  run(tanh_model(), {"activation of tanh", kOffActivation, false, 0, 2u, true,
                     "field 'activation': expected 0 (relu) or 1 (tanh), got 2"});
}

TEST(ModelFile, RandomByteFlipsNeverLoad) {
  const std::vector<std::uint8_t> full = serialize_model(relu_model());
  std::mt19937_64 gen(3);
  for (int n = 0; n < 500; ++n) {
    std::vector<std::uint8_t> b = full;
    const std::size_t at = gen() % b.size();
    b[at] ^= static_cast<std::uint8_t>(1u + gen() % 255u);
    const ModelLoad r = parse_model(b, kName);
    ASSERT_FALSE(r) << "flip at " << at;
    ASSERT_NE(r.error.find("field '"), std::string::npos) << r.error;
  }
}

// A version-1 file (same layout) is refused by the runtime loader but re-quantizes: the float
// part stays bit for bit, the fixed-point part becomes a valid version 2. A version-2 file
// re-quantizes to its own scales.
TEST(ModelFile, RequantizeAcceptsVersion1AndKeepsTheFloats) {
  const ModelFile m = relu_model();
  std::vector<std::uint8_t> b = serialize_model(m);
  const std::string v2 = testing::TempDir() + "/requant_v2.tdm", v1 = testing::TempDir() + "/requant_v1.tdm";
  std::ofstream(v2, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  put_u32(b, kOffVersion, 1u);
  fix_crc(b);
  std::ofstream(v1, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  EXPECT_NE(load_model(v1).error.find("expected 2, got 1"), std::string::npos);
  const ModelLoad same = load_model_requantized(v2);
  ASSERT_TRUE(same) << same.error;
  EXPECT_EQ(serialize_model(*same.model), serialize_model(m));
  CalibrationPeaks p;
  const ModelLoad r = load_model_requantized(v1, &p);
  ASSERT_TRUE(r) << r.error;
  EXPECT_EQ(validate_model(*r.model), "");
  for (int l = 0; l < MlpWeights::kLayers; ++l) {
    EXPECT_EQ(r.model->weights.w[l], m.weights.w[l]);
    EXPECT_EQ(r.model->weights.b[l], m.weights.b[l]);
  }
  // Read as version 1, the v2 scales stand for peaks 2^15 / 256 / 2 times smaller (hidden).
  EXPECT_GT(p.layer_peak[0], 0.0);
  EXPECT_LT(r.model->quant.hidden_scale[0], m.quant.hidden_scale[0]);
}

TEST(ModelFile, MissingFileNamesThePath) {
  const ModelLoad r = load_model("/nonexistent/dir/m.tdm");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error.rfind("/nonexistent/dir/m.tdm: cannot open", 0), 0u) << r.error;
}

TEST(ModelFile, SaveRefusesInvalidModels) {
  ModelFile m = relu_model();
  m.weights.b[1][3] = kNaN;
  const std::string path = testing::TempDir() + "/e1_invalid.tdm";
  EXPECT_EQ(save_model(path, m), path + ": not written: field 'layer[1].bias[3]': non-finite value");
  EXPECT_FALSE(std::ifstream(path).good());

  ModelFile shape = relu_model();
  shape.weights.w[2].resize(99);
  EXPECT_EQ(validate_model(shape), "field 'layer[2].weight': expected 10000 values, got 99");
  ModelFile scales = relu_model();
  scales.quant.weight_scale[0].pop_back();
  EXPECT_EQ(validate_model(scales), "field 'layer[0].weight_scale': expected 100 values, got 99");
}

}  // namespace
}  // namespace tandem::est
