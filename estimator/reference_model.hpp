#pragma once
// Deterministic reference models for tests, the benchmark and the demo, and a plain
// double-precision forward pass / rollout that serves as the ground truth the float and
// fixed-point networks are compared with. Start-up / tooling code: allocates.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "estimator/mlp_weights.hpp"
#include "estimator/model_file.hpp"

namespace tandem::est {

struct ReferenceOptions {
  std::uint64_t seed = 1;
  Activation activation = Activation::relu;
  // A trained predictor is close to "the next sample is about the last one"; random weights
  // alone make the iterated rollout wander off or blow up. With persistence a few hidden units
  // carry the newest sample through to the output (damped by 0.99) and the random units add a
  // small correction (rms ~0.02 z per step), so 50-step rollouts stay bounded.
  bool persistence = true;
};

// A plausible scaler for table velocities [m/s] and accelerations [m/s^2], jittered by seed.
Scaler reference_scaler(std::uint64_t seed);
// He (relu) or Xavier (tanh) normal weights of the paper's sizes, small biases.
MlpWeights make_reference_weights(const ReferenceOptions& opt);
// Weights plus quantize() on reference_windows(): a complete model file's content.
ModelFile make_reference_model(const ReferenceOptions& opt);
// make_reference_model() then save_model(); "" or the error message.
std::string write_reference_model(const std::string& path, const ReferenceOptions& opt);

// `count` runs of `length` samples (kChannels floats each, SI units, position-major) of smooth
// motion: per velocity channel a sum of three sinusoids (0.2-1.5 Hz) around the scaler's mean
// with about its std, the acceleration channel its analytic derivative, plus a little noise.
// The default length is one window; longer runs give a window plus its true future.
std::vector<float> reference_windows(std::uint64_t seed, int count, const Scaler& s,
                                     int length = kWindow);

// Largest |value| seen after each layer (post-activation for hidden layers, the raw output
// for the last), accumulated over calls.
using LayerPeaks = std::array<double, MlpWeights::kLayers>;

// One forward pass in double: z-scored window (kInputs) -> z-scored next sample (kChannels).
void forward_reference(const MlpWeights& w, const double* z_in, double* z_out,
                       LayerPeaks* peaks = nullptr);
// The paper's iterated rollout in double: `horizon` steps, z_out gets horizon * kChannels.
void rollout_reference(const MlpWeights& w, const double* z_window, int horizon, double* z_out,
                       LayerPeaks* peaks = nullptr);

}  // namespace tandem::est
