// The PPO and TPPO policy objectives and the value loss, as pure functions of per-sample
// quantities. Each returns the loss terms and dL/d(input) per sample, so the update loop
// chains them into the networks' backward passes; nothing here touches a network.
#pragma once

#include <span>

namespace swarm {

struct PolicyLossTerms {
  float policy_loss = 0;        // mean over the batch, to be minimised
  float clip_fraction = 0;      // PPO: fraction of samples whose ratio left [1-eps, 1+eps]
  float rollback_fraction = 0;  // TPPO: fraction of samples rolled back
  float approx_kl = 0;  // mean of (ratio - 1) - log ratio, an unbiased KL(old||new) estimate
};

// PPO clipped surrogate (Schulman et al. 2017):
// L = -mean(min(r A, clip(r, 1 - eps, 1 + eps) A)), r = exp(logp - logp_old).
// Writes dL/dlogp per sample into dlogp.
PolicyLossTerms PpoPolicyLoss(std::span<const float> logp, std::span<const float> logp_old,
                              std::span<const float> advantages, float clip,
                              std::span<float> dlogp);

// Truly PPO (Wang et al. 2019), the trust-region-triggered rollback objective:
// per sample, f = r A - alpha KL when KL >= delta and r A >= A (the update is leaving the
// trust region and still pushing), else f = r A; L = -mean(f). `kl` holds KL(old || new)
// per sample. Writes dL/dlogp and dL/dkl per sample.
PolicyLossTerms TppoPolicyLoss(std::span<const float> logp, std::span<const float> logp_old,
                               std::span<const float> advantages, std::span<const float> kl,
                               float kl_threshold, float rollback_alpha, std::span<float> dlogp,
                               std::span<float> dkl);

// Value loss 0.5 mean((V - R)^2), or with clipping 0.5 mean(max((V - R)^2,
// (V_old + clip(V - V_old, -eps, eps) - R)^2)). Writes dL/dV per sample; returns the loss.
float ValueLoss(std::span<const float> values, std::span<const float> old_values,
                std::span<const float> returns, bool clip_value, float clip,
                std::span<float> dvalues);

// The action means' bound penalty: coef * mean over the samples of sum_i max(|mean_i| -
// bound, 0)^2, over `means` (act values per sample, `samples` of them). The world clamps
// actions to [-1, 1], so the policy gradient cannot pull a mean back from beyond: it drifts
// (a soak's 130M-step run took means past +-100, where the learner refuses fragments).
// ADDS the gradient to dmeans; returns the penalty.
inline constexpr float kActionMeanBound = 1.1f;
float MeanBoundLoss(std::span<const float> means, int samples, float coef, float bound,
                    std::span<float> dmeans);

// Normalises in place to mean 0 and standard deviation 1 (unchanged if the deviation is 0).
void NormalizeAdvantages(std::span<float> advantages);

}  // namespace swarm
