#pragma once
#include "estimator/types.hpp"

namespace tandem::est {

// Every predictor (float MLP, fixed-point MLP, poly-8, constant velocity, plain or with reuse)
// has this shape, so the controller and the evaluator can swap them. All samples are in SI
// units; scaling is the predictor's own business. No method allocates or throws.
class Predictor {
 public:
  virtual ~Predictor() = default;
  virtual const char* name() const = 0;
  // Forget the history: the next kWindow pushes fill the window again.
  virtual void reset() = 0;
  // Append one measured sample (newest); the oldest falls out once the window is full.
  virtual void push(const Sample& x) = 0;
  // True once kWindow samples have been pushed since reset().
  virtual bool ready() const = 0;
  // Predict the next `horizon` samples (1..kMaxHorizon) from the current window into
  // out[0..horizon-1]. Precondition: ready(). Measured history is not changed.
  virtual void predict(int horizon, Prediction& out) = 0;
  // Reads the memory the next predict() will read (weights, carried sums) so that it is in the
  // cache; called by a real-time loop shortly before its deadline. Changes nothing.
  virtual void prefetch() const {}
};

}  // namespace tandem::est
