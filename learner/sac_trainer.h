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
  // Draws the batch's replay indices and fills the workspace's observations (normalised),
  // next observations, stored actions and rewards.
  void SampleBatch();
  // out (2 act x B, the policy's output) -> mean and clamped log_std; raw_ls keeps the
  // unclamped rows when not null.
  void SplitPolicyOutput(const nn::Matrix& out, nn::Matrix* mean, nn::Matrix* ls,
                         nn::Matrix* raw_ls) const;
  void FillNoise(nn::Matrix* eps);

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

  // A gradient step's scratch, sized for the batch in the constructor: GradientStep does
  // not allocate.
  struct Workspace {
    std::vector<int> idx;      // replay rows of the batch
    nn::Matrix obs, next_obs;  // normalised, obs x B: the policy's inputs
    // The critics' inputs: xa = (obs; stored action), then (obs; new action) in the policy
    // step; xn = (next obs; next action).
    nn::Matrix xa, xn;
    nn::Matrix out, mean, ls, raw_ls, eps;    // the policy's output, its Gaussian, the noise
    nn::Matrix action, q1, q2;                // sampled actions (act x B), Q values (1 x B)
    nn::Matrix dq, dq1, dq2, dx1, dx2;        // critic gradients: dL/dQ (1 x B), dL/d(obs; act)
    nn::Matrix daction, dmean, dls, dpolicy;  // dL/d of the sample, its Gaussian, the output
    nn::Vector logp, dlogp;
    std::vector<float> rewards, targets;
    std::vector<unsigned char> dones;  // all 0: time-limit ends still bootstrap
  } w_;
};

}  // namespace swarm
