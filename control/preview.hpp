#pragma once
// Preview feed-forward: the base's feed-forward velocity planned over the whole predicted horizon
// instead of one averaged slice of it. The plan u_1..u_n (one value per predicted step, one world
// axis) minimises
//     sum_k (u_k - v_k)^2  +  lambda * sum_k (u_k - u_{k-1})^2,     u_0 = the last feed-forward,
// i.e. it tracks the predicted velocity v_k while a change of velocity costs lambda per
// (m/s)^2 and step. The first planned value is what is sent; the plan is made again every tick.
// Because the plan sees the whole horizon, it starts to change before the predicted change
// arrives: braking for a predicted stop begins about sqrt(lambda) steps early. With a flat
// prediction (constant velocity) it is a first-order low-pass of v_1 with pole
// r = ((1 + 2 lambda) - sqrt(1 + 4 lambda)) / (2 lambda) per tick and nothing to anticipate.
// The normal equations are tridiagonal, solved in O(n) on the stack: allocation-free.
#include "estimator/types.hpp"

namespace tandem::ctrl {

// First value of the plan for one channel of `prediction` (rows [0, steps), column `channel`).
// steps in [1, est::kMaxHorizon], lambda >= 0 (0: u_1 = v_1). The rows must be finite.
double preview_first(const est::Prediction& prediction, int steps, int channel, double start,
                     double lambda);

// The per-tick pole of the plan's response to a flat prediction (0 when lambda = 0), for an
// infinitely long horizon; the test checks the solver against it.
double preview_flat_pole(double lambda);

}  // namespace tandem::ctrl
