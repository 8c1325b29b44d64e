#pragma once
#include <memory>

#include "estimator/mlp_weights.hpp"
#include "estimator/types.hpp"

namespace tandem::est {

// The paper's network 900 -> 100 -> 100 -> 100 -> 6 in float32, laid out for matrix-vector
// products on one sample at a time (the 5 ms tick never batches).
//
// Layout: every layer is stored column-major with its rows padded from 100 to kRowsPad (and
// from 6 to kOutPad for the last layer), padding zero. A column of layer 1 is the weight of one
// input (position, channel), so the 100x6 block W_k that multiplies window position k is six
// consecutive columns and any run of window positions is one contiguous slab: the reuse
// predictor multiplies "the last j positions" with a single kernel call, and the kernel keeps
// its whole accumulator column in registers while it streams weights (L2 bandwidth, not
// load/store of partial sums, is the limit). Padding keeps each column 32-byte aligned.
//
// Storage: ~380 KB allocated once in the constructor (start-up) and never resized; nothing on
// the per-tick path allocates. A single static object would allow one model per process, but
// the evaluator compares several and the reuse and plain predictors each own one, so the
// storage belongs to the object instead.
class MlpFloat {
 public:
  static constexpr int kRowsPad = 104;  // hidden width 100 rounded up to 8 floats
  static constexpr int kOutPad = 8;     // output width 6 rounded up to 8 floats

  // Throws std::invalid_argument naming the field (e.g. "MlpWeights.w[1]") whose size or values
  // are not what the paper's shape needs. Start-up only.
  explicit MlpFloat(const MlpWeights& w);
  ~MlpFloat();
  MlpFloat(const MlpFloat&) = delete;
  MlpFloat& operator=(const MlpFloat&) = delete;

  Activation activation() const { return activation_; }

  // out[0..6) = network(in[0..900)), inputs and outputs already z-scored.
  void forward(const float* in, float* out) const;

  // acc[0..kRowsPad) += (layer-1 columns of window positions first..first+count-1) * x, with x
  // holding count samples position-major. No bias. This is the building block of the reuse.
  void layer1_accumulate(int first_position, int count, const float* x, float* acc) const;

  // out[0..6) = layers 2..4 applied to act(pre1 + b1), pre1 being layer 1's kRowsPad
  // pre-activations without bias (padding rows must be zero).
  void head(const float* pre1, float* out) const;

  // Every weight and bias read into the cache (see Predictor::prefetch).
  void prefetch() const;

 private:
  struct Params;
  std::unique_ptr<Params> p_;
  Activation activation_;
};

}  // namespace tandem::est
