// PPO and TPPO training state and update: the shared Gaussian policy, the critic, Adam, the
// observation normaliser and the on-policy buffer. The losses are in ppo.h; this is the
// loop that chains them through the networks.
#pragma once

#include <memory>
#include <vector>

#include "common/nn/adam.h"
#include "common/nn/mlp.h"
#include "common/policy.h"
#include "common/running_stats.h"
#include "common/transport.h"
#include "idl/checkpoint.pb.h"
#include "idl/train_config.pb.h"

namespace swarm {

struct UpdateStats {
  float policy_loss = 0, value_loss = 0, entropy = 0, approx_kl = 0, clip_fraction = 0;
  float explained_variance = 0, grad_norm = 0, learning_rate = 0;
  int64_t samples = 0;
  int skipped_minibatches = 0;  // non-finite loss or gradient: the weights were kept
};

class PpoTrainer {
 public:
  PpoTrainer(const TrainConfig& config, int obs_size, int act_size, uint64_t seed);

  // Adds a fragment that passed intake validation: updates the normaliser, stores the
  // normalised observations, critic values and GAE advantages of every agent's steps.
  void Add(const Fragment& fragment);
  int64_t buffered() const { return size_; }
  bool Ready() const { return size_ >= config_.buffer_size(); }
  // Epochs of minibatch updates over the buffer, then clears it and bumps the version.
  // `progress` in [0, 1] drives the learning-rate schedule.
  UpdateStats Update(double progress);

  int64_t version() const { return version_; }
  int64_t updates() const { return updates_; }
  std::shared_ptr<PolicySnapshot> Snapshot() const;
  GaussianPolicy& policy() { return policy_; }
  // Every parameter (policy, then critic), flattened.
  std::vector<float> Weights() const {
    std::vector<float> w(params_.size());
    params_.Flatten(w);
    return w;
  }

  // Everything needed to continue exactly: weights, Adam, normaliser, counters, RNG.
  void SaveState(CheckpointState* state) const;
  // Returns false (and changes nothing) when the sizes do not match this trainer.
  bool LoadState(const CheckpointState& state);

  // The policy stored in a checkpoint, as actors would receive it; null when the
  // checkpoint does not match its own config.
  static std::shared_ptr<PolicySnapshot> PolicyFromCheckpoint(const CheckpointState& state);

 private:
  void Reserve(int64_t samples);

  TrainConfig config_;
  int obs_size_, act_size_;
  Rng rng_;
  GaussianPolicy policy_, old_policy_;
  nn::Mlp critic_;
  nn::ParameterSet params_;
  std::unique_ptr<nn::Adam> adam_;
  RunningStats obs_stats_;
  int64_t version_ = 0, updates_ = 0;

  // The on-policy buffer, one row per sample.
  int64_t size_ = 0;
  std::vector<float> obs_, actions_, logp_, adv_, returns_, values_;
  // Scratch.
  nn::Matrix x_, a_, v_, dmean_, dv_, old_mean_;
  nn::Vector logp_new_, kl_, ls_, dls_, old_ls_;
  std::vector<float> dlogp_, dkl_, dvalue_, mb_logp_old_, mb_adv_, mb_ret_, mb_val_, mb_v_;
  std::vector<int> order_;
};

}  // namespace swarm
