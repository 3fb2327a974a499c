// SAC training state and update: the squashed Gaussian policy, twin Q critics with target
// copies, the automatic entropy coefficient, Adam for each, and the replay buffer (saved
// with checkpoints when the config says so). The losses are in sac.h.
//
// Recurrent policies (network.lstm_size > 0, configs/csac.pbtxt) keep the replay buffer in
// whole sequences of network.sequence_length steps of one agent, each with the state the
// actor stored when it collected it (R2D2's stored state). A batch is batch_size /
// sequence_length sequences; the policy unrolls its LSTM over them from those states (the
// reset mask zeroing it where an episode starts) and trains by truncated BPTT. The twin
// critics and their targets see [obs; action; the policy's hidden state entering the step]
// (for the target: the state after the step, which the next observation enters with), that
// state held constant: no critic gradient flows into the policy's memory, as in PPO's critic.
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
  // Agent-steps held by the replay buffer.
  int64_t replay_size() const { return size_ * unit_; }

 private:
  friend class SacTrainerPeer;  // tests/learner/sac_trainer_test.cpp: gradient checks

  void GradientStep(float lr, UpdateStats* s);
  // Draws the batch's replay units (sequences when recurrent) and fills the workspace's
  // observations (normalised), next observations, stored actions and rewards; recurrent,
  // also the sequences' initial states and reset mask. Step tau of the batch's sequence j is
  // column tau * sequences + j (time-major).
  void SampleBatch();
  // Recurrent: the policy's output over the batch's sequences (kept for the policy step,
  // whose parameters are those of this pass), and its hidden states into the critics'
  // inputs.
  const nn::Matrix& UnrollPolicy();
  // The twin-Q targets (fresh noise for the next actions) into w_.targets.
  void Targets(float alpha);
  // Both critics' loss on the stored actions; adds their gradients.
  float CriticLoss();
  // The policy loss for the policy's output `out` over the batch and the noise in w_.eps,
  // through the critics (their gradients left at zero); writes dL/dout into w_.dpolicy.
  float PolicyLoss(const nn::Matrix& out, float alpha);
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

  // Steps per replay unit: sequence_length when recurrent, else 1; the LSTM's width (or 0).
  int unit_, memory_;
  // Replay ring buffer of raw observations, in units (capacity_, size_ and next_ count
  // them); the rows of a unit are contiguous.
  int64_t capacity_, size_ = 0, next_ = 0;
  std::vector<float> obs_, next_obs_, actions_, rewards_;
  std::vector<float> keep_;   // recurrent, per row: 0 where a new episode starts inside a unit
  std::vector<float> state_;  // recurrent, per unit: the state entering its first step (h, c)
  std::vector<float> mean_obs_, inv_std_obs_;

  // A gradient step's scratch, sized for the batch in the constructor: GradientStep does
  // not allocate.
  struct Workspace {
    std::vector<int> idx;      // replay units of the batch
    nn::Matrix obs, next_obs;  // normalised, obs x B: the policy's inputs
    // The critics' inputs: xa = (obs; stored action), then (obs; new action) in the policy
    // step; xn = (next obs; next action). Recurrent, each ends in the policy's hidden state
    // (memory rows): entering the step in xa, after it in xn.
    nn::Matrix xa, xn;
    nn::Matrix h0, c0, keep;  // recurrent: the sequences' initial states, the reset mask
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
