#include "tools/train/linear_init.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace tandem::train {

bool fit_linear_one_step(const std::vector<Series>& train, const std::vector<Series>& noisy,
                         const est::Scaler& scaler, int stride, double ridge, LinearOneStep& out,
                         std::string& error, const std::vector<double>& trial_weight) {
  constexpr int kC = est::kChannels, kW = est::kWindow, kF = est::kInputs + 1;
  if (stride < 1 || !(ridge > 0.0)) {
    error = "linear init: need stride >= 1 and ridge > 0";
    return false;
  }
  if (!noisy.empty() && noisy.size() != train.size()) {
    error = "linear init: " + std::to_string(noisy.size()) + " noisy trials for " +
            std::to_string(train.size()) + " training trials";
    return false;
  }
  if (!trial_weight.empty() && trial_weight.size() != train.size()) {
    error = "linear init: " + std::to_string(trial_weight.size()) + " trial weights for " +
            std::to_string(train.size()) + " training trials";
    return false;
  }
  auto z = [&](const est::Sample& v, int c) {
    const auto u = static_cast<std::size_t>(c);
    return (static_cast<double>(v[u]) - scaler.mean[u]) / scaler.std[u];
  };
  // Normal equations accumulated in blocks: a rank-k update is ~20x faster than one per row.
  constexpr int kBlock = 256;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(kF, kF), rhs = Eigen::MatrixXd::Zero(kF, kC);
  Eigen::MatrixXd x(kF, kBlock), y(kC, kBlock);
  int n = 0;
  long rows = 0;
  auto flush = [&] {
    if (n == 0) return;
    a.selfadjointView<Eigen::Lower>().rankUpdate(x.leftCols(n));
    rhs.noalias() += x.leftCols(n) * y.leftCols(n).transpose();
    rows += n;
    n = 0;
  };
  for (std::size_t ti = 0; ti < train.size(); ++ti) {
    const Series& target = train[ti];
    for (int pass = 0; pass < (noisy.empty() ? 1 : 2); ++pass) {
      const Series& in = pass == 0 ? target : noisy[ti];
      if (in.size() != target.size()) {
        error = "linear init: noisy trial " + std::to_string(ti) + " has " +
                std::to_string(in.size()) + " samples, expected " + std::to_string(target.size());
        return false;
      }
      for (std::size_t s = 0; s + kW < target.size(); s += static_cast<std::size_t>(stride)) {
        for (int k = 0; k < kW; ++k) {
          for (int c = 0; c < kC; ++c) x(k * kC + c, n) = z(in[s + static_cast<std::size_t>(k)], c);
        }
        x(kF - 1, n) = 1.0;
        // The residual over the newest input: ridge then shrinks towards persistence, not zero.
        for (int c = 0; c < kC; ++c) y(c, n) = z(target[s + kW], c) - z(in[s + kW - 1], c);
        if (!trial_weight.empty()) {
          // sqrt on both sides: x x^T and x y^T then carry the weight once.
          const double r = std::sqrt(trial_weight[ti]);
          x.col(n) *= r;
          y.col(n) *= r;
        }
        if (++n == kBlock) flush();
      }
    }
  }
  flush();
  if (rows < kF) {
    error = "linear init: " + std::to_string(rows) + " training windows, need at least " +
            std::to_string(kF);
    return false;
  }
  // Only the lower triangle is filled: LDLT reads just that one, and the trace the diagonal.
  a.diagonal().array() += ridge * a.trace() / kF;
  const Eigen::MatrixXd coef = a.ldlt().solve(rhs);  // [kF, kC]
  out.w.assign(static_cast<std::size_t>(kC) * est::kInputs, 0.0f);
  for (int c = 0; c < kC; ++c) {
    for (int i = 0; i < est::kInputs; ++i) {
      double v = coef(i, c);
      if (i == (kW - 1) * kC + c) v += 1.0;  // next = newest + residual
      if (!std::isfinite(v)) {
        error = "linear init: the least-squares fit is not finite (degenerate training data)";
        return false;
      }
      out.w[static_cast<std::size_t>(c) * est::kInputs + static_cast<std::size_t>(i)] =
          static_cast<float>(v);
    }
    out.b[static_cast<std::size_t>(c)] = static_cast<float>(coef(kF - 1, c));
  }
  return true;
}

std::vector<double> row_weights_by_share(const std::vector<Series>& train,
                                         const std::vector<int>& trial_source,
                                         const std::vector<double>& share, int stride) {
  const auto rows_of = [stride](const Series& t) {
    const auto w = static_cast<std::size_t>(est::kWindow);
    return t.size() > w ? static_cast<double>((t.size() - w - 1) / static_cast<std::size_t>(stride) + 1) : 0.0;
  };
  std::vector<double> rows(share.size(), 0.0);
  double total = 0.0;
  for (std::size_t i = 0; i < train.size(); ++i) {
    rows[static_cast<std::size_t>(trial_source[i])] += rows_of(train[i]);
    total += rows_of(train[i]);
  }
  std::vector<double> out(train.size(), 0.0);
  for (std::size_t i = 0; i < train.size(); ++i) {
    const auto s = static_cast<std::size_t>(trial_source[i]);
    out[i] = rows[s] > 0.0 ? share[s] * total / rows[s] : 0.0;
  }
  return out;
}

}  // namespace tandem::train
