// Test helpers for common/nn: random matrices from swarm::Rng and a central-difference
// gradient check with the loss accumulated in double.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>

#include "common/nn/tensor.h"
#include "common/rng.h"

namespace swarm::nn::testing {

inline Matrix RandomMatrix(Eigen::Index rows, Eigen::Index cols, Rng* rng, double scale = 1.0) {
  Matrix m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = static_cast<float>(scale * rng->Normal());
  return m;
}

inline Vector RandomVector(Eigen::Index n, Rng* rng, double scale = 1.0) {
  return RandomMatrix(n, 1, rng, scale);
}

// sum_ij w_ij * y_ij in double: the scalar loss whose dL/dy is w.
inline double Dot(const Matrix& w, const Matrix& y) {
  return (w.cast<double>().array() * y.cast<double>().array()).sum();
}

struct GradCheckOptions {
  double eps = 1e-3;   // perturbation of each float
  double rtol = 1e-2;  // relative tolerance ...
  double atol = 1e-3;  // ... plus this absolute one
};

// Perturbs each of the n floats at x by +-eps, evaluates loss() (which must read x), and
// compares (L+ - L-) / (x+ - x-) with analytic[i]. x is restored afterwards.
inline ::testing::AssertionResult CheckGradient(const std::function<double()>& loss, float* x,
                                                Eigen::Index n, const float* analytic,
                                                GradCheckOptions options = {}) {
  int failures = 0;
  std::ostringstream report;
  for (Eigen::Index i = 0; i < n; ++i) {
    const float saved = x[i];
    const float plus = static_cast<float>(saved + options.eps);
    const float minus = static_cast<float>(saved - options.eps);
    x[i] = plus;
    const double loss_plus = loss();
    x[i] = minus;
    const double loss_minus = loss();
    x[i] = saved;
    const double numeric =
        (loss_plus - loss_minus) / (static_cast<double>(plus) - static_cast<double>(minus));
    const double tolerance =
        options.atol + options.rtol * std::max(std::abs(numeric), std::abs(double{analytic[i]}));
    if (!(std::abs(numeric - analytic[i]) <= tolerance)) {
      if (failures < 8)
        report << "\n  [" << i << "] numeric " << numeric << " analytic " << analytic[i];
      ++failures;
    }
  }
  if (failures == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << failures << " of " << n << " derivatives differ" << report.str();
}

inline ::testing::AssertionResult CheckGradient(const std::function<double()>& loss, Matrix* x,
                                                const Matrix& analytic,
                                                GradCheckOptions options = {}) {
  if (x->rows() != analytic.rows() || x->cols() != analytic.cols())
    return ::testing::AssertionFailure() << "gradient has the wrong shape";
  return CheckGradient(loss, x->data(), x->size(), analytic.data(), options);
}

}  // namespace swarm::nn::testing
