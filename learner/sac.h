// Soft actor-critic (Haarnoja et al. 2018) losses as pure functions of per-sample
// quantities: twin-Q targets, the critic loss, the policy loss and the entropy-coefficient
// loss. The update loop chains them through the networks.
#pragma once

#include <span>

namespace swarm {

// y = r + gamma (1 - done) (min(q1', q2') - alpha logp'), per sample.
void SacTargets(std::span<const float> rewards, std::span<const unsigned char> dones,
                std::span<const float> q1_next, std::span<const float> q2_next,
                std::span<const float> logp_next, float alpha, float gamma,
                std::span<float> targets);

// 0.5 mean((q - y)^2); writes dL/dq.
float QLoss(std::span<const float> q, std::span<const float> targets, std::span<float> dq);

// mean(alpha logp - min(q1, q2)) over the batch; writes dL/dlogp and dL/dq1, dL/dq2 (the
// gradient goes to whichever critic gave the minimum).
float SacPolicyLoss(std::span<const float> logp, std::span<const float> q1,
                    std::span<const float> q2, float alpha, std::span<float> dlogp,
                    std::span<float> dq1, std::span<float> dq2);

// Automatic entropy coefficient: L = -log_alpha * mean(logp + target_entropy);
// returns L and writes dL/dlog_alpha.
float AlphaLoss(float log_alpha, std::span<const float> logp, float target_entropy,
                float* dlog_alpha);

}  // namespace swarm
