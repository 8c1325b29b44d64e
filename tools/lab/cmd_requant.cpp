// tandem-lab requant: rewrite a model file's fixed-point part in the current format (v2) from
// the calibration peaks its quant fields record; the float weights and scaler stay bit for bit.
#include <cstdio>
#include <string>

#include "estimator/model_file.hpp"
#include "tools/lab/lab.hpp"

namespace tandem::lab {
namespace {

int run_requant(int argc, char** argv) {
  if (argc != 3 || std::string(argv[1]) == "--help") {
    std::fputs("usage: tandem-lab requant IN.tdm OUT.tdm\n"
               "  IN: a version 1 or 2 model file; OUT: version 2, same float weights, fixed-point\n"
               "  scales re-derived (quantize_from_peaks) from the peaks IN's scales record\n",
               argc == 2 ? stdout : stderr);
    return argc == 2 ? 0 : 2;
  }
  est::CalibrationPeaks p;
  const est::ModelLoad m = est::load_model_requantized(argv[1], &p);
  if (!m) {
    std::fprintf(stderr, "tandem-lab requant: %s\n", m.error.c_str());
    return 1;
  }
  if (const std::string e = est::save_model(argv[2], *m.model); !e.empty()) {
    std::fprintf(stderr, "tandem-lab requant: %s\n", e.c_str());
    return 1;
  }
  std::printf("calibration peaks: |z| %.3f, hidden %.4g %.4g %.4g; wrote %s (version %u)\n", p.z_peak,
              p.layer_peak[0], p.layer_peak[1], p.layer_peak[2], argv[2], est::kModelVersion);
  return 0;
}

const Registrar kRegistrar({"requant", "re-derive a model file's fixed-point part (format v2)", run_requant});

}  // namespace
}  // namespace tandem::lab
