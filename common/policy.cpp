#include "common/policy.h"

#include <algorithm>
#include <vector>

#include "common/nn/gaussian.h"

namespace swarm {

nn::Activation ActivationOf(ActivationKind kind) {
  return kind == RELU ? nn::Activation::kRelu : nn::Activation::kTanh;
}

GaussianPolicy::GaussianPolicy(int obs_size, int act_size, const Network& network, Rng* init_rng,
                               bool squashed)
    : obs_size_(obs_size),
      act_size_(act_size),
      squashed_(squashed),
      mean_(obs_size, std::vector<int>(network.hidden().begin(), network.hidden().end()),
            squashed ? 2 * act_size : act_size, ActivationOf(network.activation()), init_rng,
            0.01f) {
  log_std_.value = nn::Matrix::Constant(act_size, 1, network.init_log_std());
  log_std_.grad = nn::Matrix::Zero(act_size, 1);
  nn::ParameterSet p;
  Register(&p);
  num_weights_ = p.size();
}

void GaussianPolicy::Register(nn::ParameterSet* params) {
  mean_.Register(params);
  if (!squashed_) params->Add(&log_std_);
}

bool GaussianPolicy::Load(const PolicySnapshot& s) {
  if (static_cast<int64_t>(s.weights.size()) != num_weights_) return false;
  if (!s.obs_mean.empty() && (static_cast<int>(s.obs_mean.size()) != obs_size_ ||
                              s.obs_inv_std.size() != s.obs_mean.size()))
    return false;
  nn::ParameterSet p;
  Register(&p);
  p.Unflatten(s.weights);
  obs_mean_ = s.obs_mean;
  obs_inv_std_ = s.obs_inv_std;
  return true;
}

void GaussianPolicy::NormalizeInto(std::span<const float> obs, int rows, nn::Matrix* out) const {
  if (out->rows() != obs_size_ || out->cols() != rows) out->resize(obs_size_, rows);
  const bool normalise = !obs_mean_.empty();
  for (int r = 0; r < rows; ++r) {
    const float* o = &obs[static_cast<size_t>(r) * obs_size_];
    float* col = out->col(r).data();
    if (normalise) {
      for (int k = 0; k < obs_size_; ++k)
        col[k] = std::clamp((o[k] - obs_mean_[k]) * obs_inv_std_[k], -10.0f, 10.0f);
    } else {
      std::copy(o, o + obs_size_, col);
    }
  }
}

void GaussianPolicy::Act(std::span<const float> obs, int rows, Rng* rng, bool deterministic,
                         std::span<float> actions, std::span<float> logp) {
  NormalizeInto(obs, rows, &x_);
  mean_.Infer(x_, &mu_);
  if (squashed_) {
    sq_mean_ = mu_.topRows(act_size_);
    sq_log_std_ = mu_.bottomRows(act_size_).cwiseMax(-20.0f).cwiseMin(2.0f);
    if (noise_.rows() != act_size_ || noise_.cols() != rows) noise_.resize(act_size_, rows);
    for (int r = 0; r < rows; ++r)
      for (int k = 0; k < act_size_; ++k)
        noise_(k, r) = deterministic ? 0.0f : static_cast<float>(rng->Normal());
    nn::SquashedSample(sq_mean_, sq_log_std_, noise_, &a_, &lp_);
    for (int r = 0; r < rows; ++r) {
      for (int k = 0; k < act_size_; ++k)
        actions[static_cast<size_t>(r) * act_size_ + k] = a_(k, r);
      logp[r] = lp_(r);
    }
    return;
  }
  if (noise_.rows() != act_size_ || noise_.cols() != rows) {
    noise_.resize(act_size_, rows);
    a_.resize(act_size_, rows);
  }
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < act_size_; ++k) {
      const float n = deterministic ? 0.0f : static_cast<float>(rng->Normal());
      noise_(k, r) = n;
      a_(k, r) = mu_(k, r) + std::exp(log_std_.value(k, 0)) * n;
      actions[static_cast<size_t>(r) * act_size_ + k] = a_(k, r);
    }
  ls_ = log_std_.value.col(0);
  nn::GaussianLogProb(mu_, ls_, a_, &lp_);
  for (int r = 0; r < rows; ++r) logp[r] = lp_(r);
}

}  // namespace swarm
