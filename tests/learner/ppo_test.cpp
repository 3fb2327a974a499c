#include "learner/ppo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace swarm {
namespace {

// Four samples, clip 0.2, logp_old = 0 so r = exp(logp):
//   r=1.1 A= 2: min(2.2, 2.2)   = 2.2  unclipped, dL/dlogp = -2.2/4
//   r=1.5 A= 1: min(1.5, 1.2)   = 1.2  clipped,   0
//   r=0.5 A=-1: min(-0.5, -0.8) = -0.8 clipped,   0
//   r=0.5 A= 1: min(0.5, 0.8)   = 0.5  unclipped, -0.5/4
// L = -(2.2 + 1.2 - 0.8 + 0.5) / 4 = -0.775; three ratios outside [0.8, 1.2].
TEST(PpoPolicyLoss, HandComputed) {
  const std::vector<float> logp = {std::log(1.1f), std::log(1.5f), std::log(0.5f), std::log(0.5f)};
  const std::vector<float> old(4, 0.0f), adv = {2, 1, -1, 1};
  std::vector<float> d(4);
  const PolicyLossTerms t = PpoPolicyLoss(logp, old, adv, 0.2f, d);
  EXPECT_NEAR(t.policy_loss, -0.775f, 1e-5);
  EXPECT_NEAR(t.clip_fraction, 0.75f, 1e-6);
  EXPECT_NEAR(d[0], -0.55f, 1e-5);
  EXPECT_EQ(d[1], 0.0f);
  EXPECT_EQ(d[2], 0.0f);
  EXPECT_NEAR(d[3], -0.125f, 1e-5);
  // approx KL = mean((r - 1) - log r).
  double kl = 0;
  for (float l : logp) kl += (std::exp(l) - 1) - l;
  EXPECT_NEAR(t.approx_kl, kl / 4, 1e-5);
}

// The gradient matches finite differences of the loss in each logp.
TEST(PpoPolicyLoss, GradientMatchesFiniteDifferences) {
  std::vector<float> logp = {0.05f, -0.3f, 0.4f, 0.1f, -0.02f};
  const std::vector<float> old = {0, 0, 0, 0.2f, 0}, adv = {1.5f, -0.7f, 0.3f, -2.0f, 0.9f};
  std::vector<float> d(5), scratch(5);
  PpoPolicyLoss(logp, old, adv, 0.2f, d);
  for (int i = 0; i < 5; ++i) {
    const float h = 1e-3f, x = logp[i];
    logp[i] = x + h;
    const float up = PpoPolicyLoss(logp, old, adv, 0.2f, scratch).policy_loss;
    logp[i] = x - h;
    const float down = PpoPolicyLoss(logp, old, adv, 0.2f, scratch).policy_loss;
    logp[i] = x;
    EXPECT_NEAR(d[i], (up - down) / (2 * h), 2e-3) << i;
  }
}

// delta 0.1, alpha 2:
//   r=1.5 A=1 KL=0.2:  rA = 1.5 >= A and KL >= delta: rolled back, f = 1.5 - 0.4 = 1.1
//   r=0.5 A=1 KL=0.2:  rA = 0.5 < A: f = 0.5
//   r=1.5 A=1 KL=0.05: KL < delta:   f = 1.5
// L = -(1.1 + 0.5 + 1.5) / 3; dL/dlogp = -r A / 3; dL/dKL = alpha / 3 for the first only.
TEST(TppoPolicyLoss, HandComputed) {
  const std::vector<float> logp = {std::log(1.5f), std::log(0.5f), std::log(1.5f)};
  const std::vector<float> old(3, 0.0f), adv = {1, 1, 1}, kl = {0.2f, 0.2f, 0.05f};
  std::vector<float> dlogp(3), dkl(3);
  const PolicyLossTerms t = TppoPolicyLoss(logp, old, adv, kl, 0.1f, 2.0f, dlogp, dkl);
  EXPECT_NEAR(t.policy_loss, -3.1f / 3, 1e-5);
  EXPECT_NEAR(t.rollback_fraction, 1.0f / 3, 1e-6);
  EXPECT_EQ(t.clip_fraction, 0.0f);
  EXPECT_NEAR(dlogp[0], -0.5f, 1e-5);
  EXPECT_NEAR(dlogp[1], -1.0f / 6, 1e-5);
  EXPECT_NEAR(dlogp[2], -0.5f, 1e-5);
  EXPECT_NEAR(dkl[0], 2.0f / 3, 1e-6);
  EXPECT_EQ(dkl[1], 0.0f);
  EXPECT_EQ(dkl[2], 0.0f);
}

// values (1, 2), old (0.5, 0.5), returns (0, 3), clip 0.2:
//   1: e = 1, clipped value 0.7, ec = 0.7: max(1, 0.49) -> unclipped, 0.5, dV = 1/2
//   2: e = -1, clipped value 0.7, ec = -2.3: max(1, 5.29) -> clipped, 2.645, dV = 0 (outside)
TEST(ValueLoss, HandComputedWithAndWithoutClipping) {
  const std::vector<float> v = {1, 2}, old = {0.5f, 0.5f}, ret = {0, 3};
  std::vector<float> d(2);
  EXPECT_NEAR(ValueLoss(v, old, ret, true, 0.2f, d), (0.5f + 2.645f) / 2, 1e-5);
  EXPECT_NEAR(d[0], 0.5f, 1e-6);
  EXPECT_EQ(d[1], 0.0f);
  EXPECT_NEAR(ValueLoss(v, old, ret, false, 0.2f, d), (0.5f + 0.5f) / 2, 1e-6);
  EXPECT_NEAR(d[0], 0.5f, 1e-6);
  EXPECT_NEAR(d[1], -0.5f, 1e-6);
}

// Two samples of two action values, coef 0.5, bound 1.1: only 3.1 and -2.1 are beyond it,
// by 2 and 1: L = 0.5 / 2 * (4 + 1) = 1.25; dL/dm = 0.5 / 2 * 2 * (+2, -1); the gradient is
// ADDED to what is there.
TEST(MeanBoundLoss, HandComputedAndAdded) {
  const std::vector<float> means = {0.5f, 3.1f, -1.1f, -2.1f};
  std::vector<float> d = {1, 1, 1, 1};
  EXPECT_NEAR(MeanBoundLoss(means, 2, 0.5f, kActionMeanBound, d), 1.25f, 1e-5);
  EXPECT_FLOAT_EQ(d[0], 1);
  EXPECT_NEAR(d[1], 1 + 1.0f, 1e-5);
  EXPECT_FLOAT_EQ(d[2], 1);
  EXPECT_NEAR(d[3], 1 - 0.5f, 1e-5);
  // Off, or every mean inside: nothing.
  std::vector<float> zero(4, 0.0f);
  EXPECT_EQ(MeanBoundLoss(means, 2, 0, kActionMeanBound, zero), 0);
  EXPECT_EQ(zero, std::vector<float>(4, 0.0f));
  EXPECT_EQ(MeanBoundLoss(std::vector<float>{0.3f, -1.0f}, 1, 1, kActionMeanBound, zero), 0);
}

TEST(MeanBoundLoss, GradientMatchesFiniteDifferences) {
  std::vector<float> means = {2.0f, -0.4f, -3.5f, 1.6f, 0.9f, -1.3f};
  std::vector<float> d(means.size(), 0.0f), scratch(means.size());
  MeanBoundLoss(means, 3, 0.7f, kActionMeanBound, d);
  for (size_t i = 0; i < means.size(); ++i) {
    const float h = 1e-3f, m = means[i];
    means[i] = m + h;
    const float up = MeanBoundLoss(means, 3, 0.7f, kActionMeanBound, scratch);
    means[i] = m - h;
    const float down = MeanBoundLoss(means, 3, 0.7f, kActionMeanBound, scratch);
    means[i] = m;
    EXPECT_NEAR(d[i], (up - down) / (2 * h), 2e-3) << "mean " << i;
  }
}

TEST(NormalizeAdvantages, ZeroMeanUnitDeviation) {
  std::vector<float> a = {1, 2, 3, 4};
  NormalizeAdvantages(a);
  // mean 2.5, population sd sqrt(1.25) = 1.118034
  EXPECT_NEAR(a[0], -1.5f / 1.118034f, 1e-5);
  EXPECT_NEAR(a[3], 1.5f / 1.118034f, 1e-5);
  std::vector<float> same = {3, 3, 3};
  NormalizeAdvantages(same);
  EXPECT_EQ(same[0], 3.0f);
}

}  // namespace
}  // namespace swarm
