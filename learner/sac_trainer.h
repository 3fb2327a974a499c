// SAC training state and update: the squashed Gaussian policy, twin Q critics with target
// copies, the automatic entropy coefficient, Adam for each, and the replay buffer (saved
// with checkpoints when the config says so). The losses are in sac.h.
#pragma once

#include <memory>
#include <vector>

#include "common/nn/adam.h"
#include "common/nn/mlp.h"
#include "common/policy.h"
#include "common/running_stats.h"
#include "learner/trainer.h"

namespace swarm {

class SacTrainer : public Trainer {
 public:
  SacTrainer(const TrainConfig& config, int obs_size, int act_size, uint64_t seed);

  void Add(const Fragment& fragment) override;
  bool Ready() const override;
  // Runs the gradient steps owed: sac.updates_per_step for every sac.steps_per_update
  // agent-steps added since the last call, once the buffer holds sac.buffer_init_steps and
  // a batch.
  UpdateStats Update(double progress) override;
  int64_t version() const override { return version_; }
  int64_t updates() const override { return updates_; }
  std::shared_ptr<PolicySnapshot> Snapshot() const override;
  void SaveState(CheckpointState* state) const override;
  bool LoadState(const CheckpointState& state) override;
  std::vector<float> Weights() const override;

  float alpha() const { return std::exp(log_alpha_.value(0, 0)); }
  int64_t replay_size() const { return size_; }

 private:
  void GradientStep(float lr, UpdateStats* s);
  void Gather(const std::vector<int>& idx, bool next, nn::Matrix* x) const;

  TrainConfig config_;
  int obs_size_, act_size_;
  Rng rng_;
  GaussianPolicy policy_;
  nn::Mlp q1_, q2_, q1_target_, q2_target_;
  nn::Tensor log_alpha_;
  nn::ParameterSet policy_params_, q_params_, q_target_params_, alpha_params_;
  std::unique_ptr<nn::Adam> policy_adam_, q_adam_, alpha_adam_;
  RunningStats obs_stats_;
  float target_entropy_;
  int64_t version_ = 0, updates_ = 0;
  double owed_ = 0;  // gradient steps owed

  // Replay ring buffer of raw observations.
  int64_t capacity_, size_ = 0, next_ = 0;
  std::vector<float> obs_, next_obs_, actions_, rewards_;
  std::vector<float> mean_obs_, inv_std_obs_;
};

}  // namespace swarm
