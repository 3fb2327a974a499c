// The Gaussian policy as both sides run it: observations normalised with the learner's
// running statistics, then either (PPO, TPPO) an MLP for the action mean and a
// state-independent log standard deviation, or (SAC, `squashed`) an MLP for the mean and
// the log standard deviation of a tanh-squashed Gaussian. Actors sample from it; the
// learner trains its parameters.
#pragma once

#include <span>

#include "common/nn/mlp.h"
#include "common/nn/parameters.h"
#include "common/nn/tensor.h"
#include "common/rng.h"
#include "common/transport.h"
#include "idl/train_config.pb.h"

namespace swarm {

nn::Activation ActivationOf(ActivationKind kind);

class GaussianPolicy {
 public:
  GaussianPolicy(int obs_size, int act_size, const Network& network, Rng* init_rng,
                 bool squashed = false);
  bool squashed() const { return squashed_; }

  int obs_size() const { return obs_size_; }
  int act_size() const { return act_size_; }
  nn::Mlp& mean_net() { return mean_; }
  nn::Tensor& log_std() { return log_std_; }
  // Parameters in snapshot order: the mean network, then log_std (not when squashed).
  void Register(nn::ParameterSet* params);
  int64_t num_weights() const { return num_weights_; }

  // Takes the weights and normaliser of a snapshot (sizes checked; false if they differ).
  bool Load(const PolicySnapshot& snapshot);
  // `obs` holds `rows` raw observations, row after row. Writes `rows` actions (row-major) and
  // their log-probabilities; deterministic = the mean action. No allocation after the first
  // call with a given number of rows.
  void Act(std::span<const float> obs, int rows, Rng* rng, bool deterministic,
           std::span<float> actions, std::span<float> logp);
  // Replaces the normaliser (empty vectors: none).
  void SetNormalizer(std::vector<float> mean, std::vector<float> inv_std) {
    obs_mean_ = std::move(mean), obs_inv_std_ = std::move(inv_std);
  }
  // Normalises `rows` raw observations (row-major) into columns of `out` (obs x rows).
  void NormalizeInto(std::span<const float> obs, int rows, nn::Matrix* out) const;

 private:
  int obs_size_, act_size_;
  bool squashed_;
  nn::Mlp mean_;
  nn::Tensor log_std_;
  int64_t num_weights_ = 0;
  std::vector<float> obs_mean_, obs_inv_std_;
  nn::Matrix x_, mu_, noise_, a_, sq_mean_, sq_log_std_;
  nn::Vector lp_, ls_;
};

}  // namespace swarm
