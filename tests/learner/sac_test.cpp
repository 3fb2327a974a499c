#include "learner/sac.h"

#include <gtest/gtest.h>

#include <vector>

namespace swarm {
namespace {

// gamma 0.9, alpha 0.5:
//   r=1, q1'=2, q2'=3, logp'=-1: min 2 - 0.5*(-1) = 2.5; y = 1 + 0.9*2.5 = 3.25
//   r=0, q1'=4, q2'=1, logp'= 2: min 1 - 0.5*2   = 0;   y = 0 + 0.9*0   = 0
//   r=2, done:                                          y = 2
TEST(Sac, TargetsHandComputed) {
  const std::vector<float> r = {1, 0, 2}, q1 = {2, 4, 9}, q2 = {3, 1, 9}, lp = {-1, 2, 9};
  const std::vector<unsigned char> d = {0, 0, 1};
  std::vector<float> y(3);
  SacTargets(r, d, q1, q2, lp, 0.5f, 0.9f, y);
  EXPECT_NEAR(y[0], 3.25f, 1e-6);
  EXPECT_NEAR(y[1], 0.0f, 1e-6);
  EXPECT_NEAR(y[2], 2.0f, 1e-6);
}

// q (1, 3), y (2, 2): 0.5 * (1 + 1) / 2 = 0.5; dq = (-1, 1) / 2.
TEST(Sac, QLossHandComputed) {
  const std::vector<float> q = {1, 3}, y = {2, 2};
  std::vector<float> dq(2);
  EXPECT_NEAR(QLoss(q, y, dq), 0.5f, 1e-6);
  EXPECT_NEAR(dq[0], -0.5f, 1e-6);
  EXPECT_NEAR(dq[1], 0.5f, 1e-6);
}

// alpha 0.2: sample 1 logp -1, q (1, 2): 0.2*(-1) - 1 = -1.2; sample 2 logp 0.5, q (3, 0.5):
// 0.1 - 0.5 = -0.4. L = -0.8. The gradient goes to the smaller critic.
TEST(Sac, PolicyLossHandComputed) {
  const std::vector<float> lp = {-1, 0.5f}, q1 = {1, 3}, q2 = {2, 0.5f};
  std::vector<float> dlp(2), dq1(2), dq2(2);
  EXPECT_NEAR(SacPolicyLoss(lp, q1, q2, 0.2f, dlp, dq1, dq2), -0.8f, 1e-6);
  EXPECT_NEAR(dlp[0], 0.1f, 1e-6);
  EXPECT_NEAR(dq1[0], -0.5f, 1e-6);
  EXPECT_EQ(dq2[0], 0.0f);
  EXPECT_EQ(dq1[1], 0.0f);
  EXPECT_NEAR(dq2[1], -0.5f, 1e-6);
}

// log alpha 0.5, logp (-2, -4), target entropy 1: mean(logp + 1) = -2;
// L = -0.5 * -2 = 1, dL/dlog_alpha = 2: descent lowers alpha while the entropy (3) is
// above its target (1).
TEST(Sac, AlphaLossHandComputed) {
  const std::vector<float> lp = {-2, -4};
  float d = 0;
  EXPECT_NEAR(AlphaLoss(0.5f, lp, 1.0f, &d), 1.0f, 1e-6);
  EXPECT_NEAR(d, 2.0f, 1e-6);
}

}  // namespace
}  // namespace swarm
