#include "learner/ppo.h"

#include <algorithm>
#include <cmath>

namespace swarm {

PolicyLossTerms PpoPolicyLoss(std::span<const float> logp, std::span<const float> logp_old,
                              std::span<const float> advantages, float clip,
                              std::span<float> dlogp) {
  PolicyLossTerms t;
  const size_t n = logp.size();
  const float inv_n = 1.0f / static_cast<float>(n);
  double loss = 0, kl = 0;
  int clipped = 0;
  for (size_t i = 0; i < n; ++i) {
    const float log_ratio = logp[i] - logp_old[i];
    const float r = std::exp(log_ratio);
    const float a = advantages[i];
    const float rc = std::clamp(r, 1.0f - clip, 1.0f + clip);
    const float unclipped = r * a, clipped_term = rc * a;
    // The min picks the unclipped term unless the clipped one is smaller; the clipped term
    // has no gradient when r is outside the range.
    const bool use_unclipped = unclipped <= clipped_term;
    loss -= use_unclipped ? unclipped : clipped_term;
    dlogp[i] = use_unclipped ? -a * r * inv_n : 0.0f;
    clipped += r < 1.0f - clip || r > 1.0f + clip;
    kl += (r - 1.0f) - log_ratio;
  }
  t.policy_loss = static_cast<float>(loss * inv_n);
  t.clip_fraction = clipped * inv_n;
  t.approx_kl = static_cast<float>(kl * inv_n);
  return t;
}

PolicyLossTerms TppoPolicyLoss(std::span<const float> logp, std::span<const float> logp_old,
                               std::span<const float> advantages, std::span<const float> kl,
                               float kl_threshold, float rollback_alpha, std::span<float> dlogp,
                               std::span<float> dkl) {
  PolicyLossTerms t;
  const size_t n = logp.size();
  const float inv_n = 1.0f / static_cast<float>(n);
  double loss = 0, approx = 0;
  int rolled_back = 0;
  for (size_t i = 0; i < n; ++i) {
    const float log_ratio = logp[i] - logp_old[i];
    const float r = std::exp(log_ratio);
    const float a = advantages[i];
    const bool rollback = kl[i] >= kl_threshold && r * a >= a;
    loss -= r * a - (rollback ? rollback_alpha * kl[i] : 0.0f);
    dlogp[i] = -a * r * inv_n;
    dkl[i] = rollback ? rollback_alpha * inv_n : 0.0f;
    rolled_back += rollback;
    approx += (r - 1.0f) - log_ratio;
  }
  t.policy_loss = static_cast<float>(loss * inv_n);
  t.rollback_fraction = rolled_back * inv_n;
  t.approx_kl = static_cast<float>(approx * inv_n);
  return t;
}

float MeanBoundLoss(std::span<const float> means, int samples, float coef, float bound,
                    std::span<float> dmeans) {
  if (coef == 0 || samples == 0) return 0;
  const float k = coef / static_cast<float>(samples);
  double loss = 0;
  for (size_t i = 0; i < means.size(); ++i) {
    const float over = std::fabs(means[i]) - bound;
    if (!(over > 0)) continue;
    loss += static_cast<double>(over) * over;
    dmeans[i] += 2 * k * std::copysign(over, means[i]);
  }
  return static_cast<float>(loss * k);
}

float ValueLoss(std::span<const float> values, std::span<const float> old_values,
                std::span<const float> returns, bool clip_value, float clip,
                std::span<float> dvalues) {
  const size_t n = values.size();
  const float inv_n = 1.0f / static_cast<float>(n);
  double loss = 0;
  for (size_t i = 0; i < n; ++i) {
    const float e = values[i] - returns[i];
    if (!clip_value) {
      loss += 0.5 * e * e;
      dvalues[i] = e * inv_n;
      continue;
    }
    const float delta = std::clamp(values[i] - old_values[i], -clip, clip);
    const float ec = old_values[i] + delta - returns[i];
    if (e * e >= ec * ec) {
      loss += 0.5 * e * e;
      dvalues[i] = e * inv_n;
    } else {
      loss += 0.5 * ec * ec;
      // d(clipped value)/dV is 1 inside the clip range, 0 outside.
      const bool inside = std::fabs(values[i] - old_values[i]) < clip;
      dvalues[i] = inside ? ec * inv_n : 0.0f;
    }
  }
  return static_cast<float>(loss * inv_n);
}

void NormalizeAdvantages(std::span<float> advantages) {
  const size_t n = advantages.size();
  if (n < 2) return;
  double mean = 0, var = 0;
  for (float a : advantages) mean += a;
  mean /= n;
  for (float a : advantages) var += (a - mean) * (a - mean);
  const double sd = std::sqrt(var / n);
  if (sd <= 1e-8) return;
  for (float& a : advantages) a = static_cast<float>((a - mean) / (sd + 1e-8));
}

}  // namespace swarm
