#include "control/preview.hpp"

#include <array>
#include <cmath>

namespace tandem::ctrl {

double preview_first(const est::Prediction& prediction, int steps, int channel, double start,
                     double lambda) {
  if (steps < 1) return start;
  if (steps > est::kMaxHorizon) steps = est::kMaxHorizon;
  const auto v = [&](int k) {
    return static_cast<double>(
        prediction[static_cast<std::size_t>(k)][static_cast<std::size_t>(channel)]);
  };
  if (lambda <= 0.0) return v(0);
  // Row k (0-based) of the normal equations:
  //   -lambda u_{k-1} + (1 + 2 lambda) u_k - lambda u_{k+1} = v_k   (last row: 1 + lambda, no
  //   u_{k+1})
  // with u_{-1} = start moved to the right-hand side. Thomas algorithm: forward sweep, then back
  // substitution down to u_0, the value sent.
  std::array<double, est::kMaxHorizon> c{};  // modified super-diagonal
  std::array<double, est::kMaxHorizon> d{};  // modified right-hand side
  for (int k = 0; k < steps; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const double diag = 1.0 + (k + 1 < steps ? 2.0 : 1.0) * lambda;
    const double rhs = v(k) + (k == 0 ? lambda * start : 0.0);
    const double m = k == 0 ? diag : diag + lambda * c[i - 1];
    c[i] = -lambda / m;
    d[i] = k == 0 ? rhs / m : (rhs + lambda * d[i - 1]) / m;
  }
  double u = d[static_cast<std::size_t>(steps - 1)];
  for (int k = steps - 2; k >= 0; --k) {
    const auto i = static_cast<std::size_t>(k);
    u = d[i] - c[i] * u;
  }
  return u;
}

double preview_flat_pole(double lambda) {
  if (lambda <= 0.0) return 0.0;
  return ((1.0 + 2.0 * lambda) - std::sqrt(1.0 + 4.0 * lambda)) / (2.0 * lambda);
}

}  // namespace tandem::ctrl
