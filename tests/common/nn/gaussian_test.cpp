#include "common/nn/gaussian.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/common/nn/gradcheck.h"

namespace swarm::nn {
namespace {

using testing::CheckGradient;
using testing::RandomMatrix;
using testing::RandomVector;

constexpr double kHalfLog2Pi = 0.91893853320467274;

double Sum(const Vector& v, const Vector& w) { return w.cast<double>().dot(v.cast<double>()); }

// ---- hand-computed values ----

TEST(Gaussian, LogProbOfTheMeanUnderAStandardNormal) {
  const Matrix mean = Matrix::Zero(3, 2);
  const Vector log_std = Vector::Zero(3);
  Vector logp;
  GaussianLogProb(mean, log_std, mean, &logp);
  ASSERT_EQ(logp.size(), 2);
  EXPECT_NEAR(logp(0), -3 * kHalfLog2Pi, 1e-6);
  // One standard deviation away in one dim, std e^1 in another: -1/2 and -1 more.
  Matrix action = Matrix::Zero(3, 2);
  Vector ls(3);
  ls << 0, 1, 0;
  action(0, 1) = 1;
  action(1, 1) = std::exp(1.0f);
  GaussianLogProb(mean, ls, action, &logp);
  EXPECT_NEAR(logp(0), -3 * kHalfLog2Pi - 1, 1e-6);
  EXPECT_NEAR(logp(1), -3 * kHalfLog2Pi - 1 - 0.5 - 0.5, 1e-6);
}

TEST(Gaussian, EntropyOfAStandardNormalPerDimension) {
  EXPECT_NEAR(GaussianEntropy(Vector::Zero(1)), 0.5 + kHalfLog2Pi, 1e-6);  // 1.4189...
  Vector ls(2);
  ls << std::log(2.0f), 0;
  EXPECT_NEAR(GaussianEntropy(ls), 2 * (0.5 + kHalfLog2Pi) + std::log(2.0), 1e-6);
}

TEST(Gaussian, KlOfUnitShiftIsOneHalfPerDimension) {
  const Matrix mean_old = Matrix::Zero(3, 4), mean_new = Matrix::Ones(3, 4);
  const Vector ls = Vector::Zero(3);
  Vector kl;
  GaussianKl(mean_old, ls, mean_new, ls, &kl);
  ASSERT_EQ(kl.size(), 4);
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(kl(j), 1.5, 1e-6);
  // N(0,1) || N(0,2): log 2 + 1/8 - 1/2; KL of a distribution with itself is 0.
  Vector ls_new(3);
  ls_new << std::log(2.0f), 0, 0;
  GaussianKl(mean_old, ls, mean_old, ls_new, &kl);
  EXPECT_NEAR(kl(0), std::log(2.0) + 0.125 - 0.5, 1e-6);
  GaussianKl(mean_new, ls_new, mean_new, ls_new, &kl);
  EXPECT_NEAR(kl(0), 0.0, 1e-6);
}

TEST(Gaussian, SquashedSampleAtZeroNoise) {
  const Matrix mean = Matrix::Zero(2, 1), noise = Matrix::Zero(2, 1);
  Matrix log_std(2, 1);
  log_std << 0, -1;
  Matrix action;
  Vector logp;
  SquashedSample(mean, log_std, noise, &action, &logp);
  EXPECT_EQ(action, Matrix::Zero(2, 1));
  EXPECT_NEAR(logp(0), -2 * kHalfLog2Pi + 1 - 2 * std::log(1 + 1e-6), 1e-6);
}

TEST(Gaussian, SquashedSampleByHand) {
  Matrix mean(1, 1), log_std(1, 1), noise(1, 1);
  mean << 0.3f;
  log_std << -0.5f;
  noise << 1.2f;
  Matrix action;
  Vector logp;
  SquashedSample(mean, log_std, noise, &action, &logp);
  const double u = 0.3 + std::exp(-0.5) * 1.2, a = std::tanh(u);
  EXPECT_NEAR(action(0, 0), a, 1e-6);
  EXPECT_NEAR(logp(0), -0.5 * 1.44 + 0.5 - kHalfLog2Pi - std::log(1 - a * a + 1e-6), 1e-5);
}

// ---- gradients against finite differences ----

TEST(Gaussian, LogProbBackwardMatchesFiniteDifferences) {
  Rng rng(1);
  Matrix mean = RandomMatrix(3, 5, &rng);
  Vector log_std = RandomVector(3, &rng, 0.5);
  const Matrix action = RandomMatrix(3, 5, &rng);
  const Vector w = RandomVector(5, &rng);
  Matrix dmean;
  Vector dls = Vector::Zero(3), logp;
  GaussianLogProbBackward(mean, log_std, action, w, &dmean, &dls);
  auto loss = [&] {
    GaussianLogProb(mean, log_std, action, &logp);
    return Sum(logp, w);
  };
  EXPECT_TRUE(CheckGradient(loss, &mean, dmean));
  EXPECT_TRUE(CheckGradient(loss, log_std.data(), 3, dls.data()));
}

TEST(Gaussian, BackwardFunctionsAddIntoLogStd) {
  Rng rng(2);
  const Matrix mean = RandomMatrix(2, 3, &rng), action = RandomMatrix(2, 3, &rng);
  const Vector log_std = RandomVector(2, &rng), w = RandomVector(3, &rng);
  Matrix dmean;
  Vector once = Vector::Zero(2), twice = Vector::Constant(2, 1.0f);
  GaussianLogProbBackward(mean, log_std, action, w, &dmean, &once);
  GaussianLogProbBackward(mean, log_std, action, w, &dmean, &twice);
  EXPECT_LT((twice - once - Vector::Ones(2)).cwiseAbs().maxCoeff(), 1e-6);
  Vector e = Vector::Constant(2, 0.5f);
  GaussianEntropyBackward(log_std, -0.25f, &e);
  EXPECT_EQ(e, Vector::Constant(2, 0.25f));
}

TEST(Gaussian, EntropyBackwardMatchesFiniteDifferences) {
  Rng rng(3);
  Vector log_std = RandomVector(4, &rng);
  Vector dls = Vector::Zero(4);
  GaussianEntropyBackward(log_std, 0.7f, &dls);
  auto loss = [&] { return 0.7 * GaussianEntropy(log_std); };
  EXPECT_TRUE(CheckGradient(loss, log_std.data(), 4, dls.data()));
}

TEST(Gaussian, KlBackwardMatchesFiniteDifferences) {
  Rng rng(4);
  const Matrix mean_old = RandomMatrix(3, 6, &rng);
  const Vector ls_old = RandomVector(3, &rng, 0.5);
  Matrix mean_new = mean_old + RandomMatrix(3, 6, &rng, 0.5);
  Vector ls_new = ls_old + RandomVector(3, &rng, 0.3);
  const Vector w = RandomVector(6, &rng);
  Matrix dmean;
  Vector dls = Vector::Zero(3), kl;
  GaussianKlBackward(mean_old, ls_old, mean_new, ls_new, w, &dmean, &dls);
  auto loss = [&] {
    GaussianKl(mean_old, ls_old, mean_new, ls_new, &kl);
    return Sum(kl, w);
  };
  EXPECT_TRUE(CheckGradient(loss, &mean_new, dmean));
  EXPECT_TRUE(CheckGradient(loss, ls_new.data(), 3, dls.data()));
}

TEST(Gaussian, KlIsNonNegativeAndZeroOnlyForEqualDistributions) {
  Rng rng(5);
  const Matrix m = RandomMatrix(3, 50, &rng), m2 = RandomMatrix(3, 50, &rng);
  const Vector ls = RandomVector(3, &rng), ls2 = RandomVector(3, &rng);
  Vector kl;
  GaussianKl(m, ls, m2, ls2, &kl);
  EXPECT_GT(kl.minCoeff(), 0.0f);
  GaussianKl(m, ls, m, ls, &kl);
  EXPECT_LT(kl.cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Gaussian, SquashedSampleBackwardMatchesFiniteDifferences) {
  Rng rng(6);
  Matrix mean = RandomMatrix(3, 5, &rng, 0.7);
  Matrix log_std = RandomMatrix(3, 5, &rng, 0.4).array() - 0.5f;
  const Matrix noise = RandomMatrix(3, 5, &rng);
  const Matrix wa = RandomMatrix(3, 5, &rng);
  const Vector wl = RandomVector(5, &rng);
  Matrix dmean, dls, action;
  Vector logp;
  SquashedSampleBackward(mean, log_std, noise, wa, wl, &dmean, &dls);
  auto loss = [&] {
    SquashedSample(mean, log_std, noise, &action, &logp);
    return testing::Dot(wa, action) + Sum(logp, wl);
  };
  EXPECT_TRUE(CheckGradient(loss, &mean, dmean));
  EXPECT_TRUE(CheckGradient(loss, &log_std, dls));
  // Each path on its own.
  SquashedSampleBackward(mean, log_std, noise, wa, Vector::Zero(5), &dmean, &dls);
  auto action_only = [&] {
    SquashedSample(mean, log_std, noise, &action, &logp);
    return testing::Dot(wa, action);
  };
  EXPECT_TRUE(CheckGradient(action_only, &mean, dmean));
  EXPECT_TRUE(CheckGradient(action_only, &log_std, dls));
  SquashedSampleBackward(mean, log_std, noise, Matrix::Zero(3, 5), wl, &dmean, &dls);
  auto logp_only = [&] {
    SquashedSample(mean, log_std, noise, &action, &logp);
    return Sum(logp, wl);
  };
  EXPECT_TRUE(CheckGradient(logp_only, &mean, dmean));
  EXPECT_TRUE(CheckGradient(logp_only, &log_std, dls));
}

TEST(ClampLogStd, ClampsToTheBoundsAndSaysWhere) {
  const Matrix raw = (Matrix(1, 4) << -30, -20, 2, 5).finished();
  Matrix ls;
  ClampLogStd(raw, &ls);
  EXPECT_EQ(ls, (Matrix(1, 4) << kLogStdMin, -20, 2, kLogStdMax).finished());
  EXPECT_TRUE(LogStdClamped(-30));
  EXPECT_FALSE(LogStdClamped(kLogStdMin));
  EXPECT_FALSE(LogStdClamped(0));
  EXPECT_FALSE(LogStdClamped(kLogStdMax));
  EXPECT_TRUE(LogStdClamped(5));
}

}  // namespace
}  // namespace swarm::nn
