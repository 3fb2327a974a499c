#include "learner/gae.h"

#include <gtest/gtest.h>

#include <vector>

namespace swarm {
namespace {

// A hand-computed 5-step trajectory with an episode end after step 2 (gamma 0.9, lambda 0.8,
// gamma lambda 0.72):
//   t=4: delta = 1 + 0.9*0.6 - 0.1 = 1.44;          A = 1.44
//   t=3: delta = 0 + 0.9*0.1 - 0.2 = -0.11;         A = -0.11 + 0.72*1.44 = 0.9268
//   t=2: done, delta = 2 - 0.3 = 1.7;                A = 1.7
//   t=1: delta = 0 + 0.9*0.3 - 0.4 = -0.13;         A = -0.13 + 0.72*1.7 = 1.094
//   t=0: delta = 1 + 0.9*0.4 - 0.5 = 0.86;          A = 0.86 + 0.72*1.094 = 1.64768
TEST(Gae, HandComputedTrajectory) {
  const std::vector<float> rewards = {1, 0, 2, 0, 1};
  const std::vector<float> values = {0.5f, 0.4f, 0.3f, 0.2f, 0.1f, 0.6f};
  const std::vector<unsigned char> dones = {0, 0, 1, 0, 0};
  std::vector<float> adv(5), ret(5);
  Gae(rewards, values, dones, 0.9f, 0.8f, adv, ret);
  const float expected[] = {1.64768f, 1.094f, 1.7f, 0.9268f, 1.44f};
  for (int t = 0; t < 5; ++t) {
    EXPECT_NEAR(adv[t], expected[t], 1e-5) << t;
    EXPECT_NEAR(ret[t], expected[t] + values[t], 1e-5) << t;
  }
}

// lambda = 1 gives discounted returns minus the baseline; lambda = 0 the one-step TD error.
TEST(Gae, LambdaLimits) {
  const std::vector<float> rewards = {1, 1, 1};
  const std::vector<float> values = {0, 0, 0, 10};
  const std::vector<unsigned char> dones = {0, 0, 0};
  std::vector<float> adv(3), ret(3);
  Gae(rewards, values, dones, 0.5f, 1.0f, adv, ret);
  EXPECT_NEAR(adv[0], 1 + 0.5f + 0.25f + 0.125f * 10, 1e-6);  // 3.0
  Gae(rewards, values, dones, 0.5f, 0.0f, adv, ret);
  EXPECT_NEAR(adv[0], 1.0f, 1e-6);
  EXPECT_NEAR(adv[2], 1 + 0.5f * 10, 1e-6);
}

}  // namespace
}  // namespace swarm

namespace swarm {
namespace {

// Truncation after step 1 bootstraps from the final observation's value (5) but does not
// carry advantages across: gamma 0.5, lambda 1.
//   t=2: delta = 1 + 0.5*4 - 0 = 3;     A = 3
//   t=1: delta = 0 + 0.5*5 - 1 = 1.5;   A = 1.5 (cut)
//   t=0: delta = 1 + 0.5*1 - 2 = -0.5;  A = -0.5 + 0.5*1.5 = 0.25
TEST(Gae, TruncatedEpisodesBootstrapFromTheFinalObservation) {
  const std::vector<float> rewards = {1, 0, 1}, values = {2, 1, 0, 4}, finals = {0, 5, 0};
  const std::vector<unsigned char> dones = {0, 1, 0};
  std::vector<float> adv(3), ret(3);
  GaeTruncated(rewards, values, dones, finals, 0.5f, 1.0f, adv, ret);
  EXPECT_NEAR(adv[2], 3.0f, 1e-6);
  EXPECT_NEAR(adv[1], 1.5f, 1e-6);
  EXPECT_NEAR(adv[0], 0.25f, 1e-6);
  EXPECT_NEAR(ret[1], 2.5f, 1e-6);
}

}  // namespace
}  // namespace swarm
