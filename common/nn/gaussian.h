// Gaussian policy heads as pure functions over a batch: one column per sample, one row per
// action dimension. Outputs are resized only when their shape differs.
//
// Diagonal Gaussian with a state-independent log_std (act x 1), as in PPO: log-probability,
// entropy and the closed-form KL(old || new) that tppo's rollback uses, each with its
// backward pass. "Backward" functions write the mean gradient and ADD the log_std gradient
// (summed over the batch), so a caller zeroes dlog_std once and adds several terms into it.
//
// Tanh-squashed Gaussian for SAC, with a state-dependent log_std (act x B; the caller clamps
// it with ClampLogStd): a reparameterised sample and its log-probability.
#pragma once

#include "common/nn/tensor.h"

namespace swarm::nn {

// logp_j = sum_i log N(action_ij; mean_ij, exp(log_std_i)).
void GaussianLogProb(const Matrix& mean, const Vector& log_std, const Matrix& action, Vector* logp);
// Given dL/dlogp_j: writes dL/dmean (act x B), adds dL/dlog_std summed over the batch.
void GaussianLogProbBackward(const Matrix& mean, const Vector& log_std, const Matrix& action,
                             const Vector& dlogp, Matrix* dmean, Vector* dlog_std);

// Entropy of one sample's distribution: sum_i (0.5 + 0.5 log(2 pi) + log_std_i).
float GaussianEntropy(const Vector& log_std);
// Adds dentropy * dH/dlog_std (= dentropy in every row).
void GaussianEntropyBackward(const Vector& log_std, float dentropy, Vector* dlog_std);

// kl_j = KL(N(mean_old_j, std_old) || N(mean_new_j, std_new))
//      = sum_i log(std_new/std_old) + (std_old^2 + (mean_old - mean_new)^2) / (2 std_new^2) - 1/2.
void GaussianKl(const Matrix& mean_old, const Vector& log_std_old, const Matrix& mean_new,
                const Vector& log_std_new, Vector* kl);
// Given dL/dkl_j: writes dL/dmean_new, adds dL/dlog_std_new summed over the batch. The old
// distribution is a constant.
void GaussianKlBackward(const Matrix& mean_old, const Vector& log_std_old, const Matrix& mean_new,
                        const Vector& log_std_new, const Vector& dkl, Matrix* dmean_new,
                        Vector* dlog_std_new);

// The bounds of a state-dependent log_std (SAC's usual ones), and the clamp to them.
inline constexpr float kLogStdMin = -20.0f, kLogStdMax = 2.0f;
template <class Derived>
void ClampLogStd(const Eigen::MatrixBase<Derived>& raw, Matrix* log_std) {
  *log_std = raw.cwiseMax(kLogStdMin).cwiseMin(kLogStdMax);
}
// Whether ClampLogStd moves this value (no gradient passes the clamp there).
inline bool LogStdClamped(float raw) { return raw < kLogStdMin || raw > kLogStdMax; }

// u = mean + exp(log_std) * noise, action = tanh(u),
// logp_j = sum_i [log N(u_ij; mean_ij, exp(log_std_ij)) - log(1 - tanh(u_ij)^2 + 1e-6)].
void SquashedSample(const Matrix& mean, const Matrix& log_std, const Matrix& noise, Matrix* action,
                    Vector* logp);
// Reparameterised gradients, noise held fixed: given dL/daction (act x B) and dL/dlogp (B),
// writes (does not add) dL/dmean and dL/dlog_std, through both the action and logp.
void SquashedSampleBackward(const Matrix& mean, const Matrix& log_std, const Matrix& noise,
                            const Matrix& daction, const Vector& dlogp, Matrix* dmean,
                            Matrix* dlog_std);

}  // namespace swarm::nn
