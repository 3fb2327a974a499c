#include "learner/sac.h"

#include <algorithm>

namespace swarm {

void SacTargets(std::span<const float> rewards, std::span<const unsigned char> dones,
                std::span<const float> q1_next, std::span<const float> q2_next,
                std::span<const float> logp_next, float alpha, float gamma,
                std::span<float> targets) {
  for (size_t i = 0; i < rewards.size(); ++i) {
    const float soft = std::min(q1_next[i], q2_next[i]) - alpha * logp_next[i];
    targets[i] = rewards[i] + (dones[i] ? 0.0f : gamma * soft);
  }
}

float QLoss(std::span<const float> q, std::span<const float> targets, std::span<float> dq) {
  const float inv_n = 1.0f / static_cast<float>(q.size());
  double loss = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    const float e = q[i] - targets[i];
    loss += 0.5 * e * e;
    dq[i] = e * inv_n;
  }
  return static_cast<float>(loss * inv_n);
}

float SacPolicyLoss(std::span<const float> logp, std::span<const float> q1,
                    std::span<const float> q2, float alpha, std::span<float> dlogp,
                    std::span<float> dq1, std::span<float> dq2) {
  const float inv_n = 1.0f / static_cast<float>(logp.size());
  double loss = 0;
  for (size_t i = 0; i < logp.size(); ++i) {
    const bool first = q1[i] <= q2[i];
    loss += alpha * logp[i] - (first ? q1[i] : q2[i]);
    dlogp[i] = alpha * inv_n;
    dq1[i] = first ? -inv_n : 0.0f;
    dq2[i] = first ? 0.0f : -inv_n;
  }
  return static_cast<float>(loss * inv_n);
}

float AlphaLoss(float log_alpha, std::span<const float> logp, float target_entropy,
                float* dlog_alpha) {
  double mean = 0;
  for (float l : logp) mean += l + target_entropy;
  mean /= static_cast<double>(logp.size());
  *dlog_alpha = static_cast<float>(-mean);
  return static_cast<float>(-log_alpha * mean);
}

}  // namespace swarm
