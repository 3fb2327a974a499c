// PPO and TPPO training state and update: the shared Gaussian policy, the critic, Adam, the
// observation normaliser and the on-policy buffer. The losses are in ppo.h; this is the
// loop that chains them through the networks.
//
// Recurrent policies (network.lstm_size > 0) train on sequences of network.sequence_length
// steps, each starting from the state the actor stored when it collected it (truncated
// back-propagation through time); minibatches hold batch_size / sequence_length whole
// sequences. The critic sees the observation and the policy's hidden state entering the
// step (no gradient flows from the critic into the policy).
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "common/messages.h"
#include "common/nn/adam.h"
#include "common/nn/mlp.h"
#include "common/policy.h"
#include "common/running_stats.h"
#include "idl/checkpoint.pb.h"
#include "idl/train_config.pb.h"
#include "learner/ppo.h"
#include "learner/trainer.h"

namespace swarm {

class PpoTrainer : public Trainer {
 public:
  PpoTrainer(const TrainConfig& config, int obs_size, int act_size, uint64_t seed);

  // Adds a fragment that passed intake validation: updates the normaliser, stores the
  // normalised observations, critic values and GAE advantages of every agent's steps.
  void Add(const Fragment& fragment) override;
  bool Ready() const override { return size_ >= config_.buffer_size(); }
  // Epochs of minibatch updates over the buffer, then clears it and bumps the version.
  // `progress` in [0, 1] drives the learning-rate schedule.
  UpdateStats Update(double progress) override;

  int64_t version() const override { return version_; }
  int64_t updates() const override { return updates_; }
  std::shared_ptr<PolicySnapshot> Snapshot() const override;
  // Every parameter (policy, then critic), flattened.
  std::vector<float> Weights() const override {
    std::vector<float> w(params_.size());
    params_.Flatten(w);
    return w;
  }

  // Everything needed to continue exactly: weights, Adam, normaliser, counters, RNG.
  void SaveState(CheckpointState* state) const override;
  // Returns false (and changes nothing) when the sizes do not match this trainer.
  bool LoadState(const CheckpointState& state) override;

 private:
  void Reserve(int64_t samples);
  // Recurrent Add: the critic's values of every step (steps x agents, in the fragment's
  // (t, a) order), of the bootstrap row and of the ended episodes' last observations.
  void RecurrentValues(const Fragment& f, std::vector<float>* values, std::vector<float>* bootstrap,
                       std::vector<float>* final_value);
  // Feed-forward Add, the same from x_ (the fragment's normalised observations).
  void FeedForwardValues(const Fragment& f, std::vector<float>* values,
                         std::vector<float>* bootstrap, std::vector<float>* final_value);
  // Gathers minibatch columns for units order_[start, start + units).
  void Gather(int64_t start, int units);

  // An update's scheduled coefficients: learning rate, entropy beta, clip epsilon.
  struct Coefficients {
    float lr, beta, clip;
  };
  // With normalize_values: takes the buffer's returns into the statistics and scales the
  // critic's targets and old values by them; returns the returns' variance (else 1).
  float NormalizeValueTargets();
  // The epochs of shuffled minibatches over the buffer; returns how many minibatches ran.
  int Epochs(const Coefficients& k, float value_var, UpdateStats* s);
  // Forward, backward and the clipped Adam step on the gathered minibatch.
  void MinibatchStep(const Coefficients& k, float value_var, UpdateStats* s);
  // The policy loss of the minibatch, its gradient added to the policy's; writes the entropy.
  PolicyLossTerms PolicyBackward(const Coefficients& k, float* entropy);
  // TPPO: the KL of the old policy to `mean` (this minibatch's) and the rollback objective.
  PolicyLossTerms TppoLoss(const nn::Matrix& mean, std::span<const float> logp_new);
  // TPPO: adds the rollback term's gradient through the KL into dmean_ and dls_.
  void TppoKlBackward(const nn::Matrix& mean);
  // The value loss of the minibatch, its gradient added to the critic's.
  float CriticBackward(float clip);
  // Empties the on-policy buffer.
  void ClearBuffer();

  TrainConfig config_;
  int obs_size_, act_size_;
  Rng rng_;
  GaussianPolicy policy_, old_policy_;
  nn::Mlp critic_;
  nn::ParameterSet params_;
  std::unique_ptr<nn::Adam> adam_;
  RunningStats obs_stats_;
  RunningStats value_stats_{1};  // returns, with normalize_values
  int64_t version_ = 0, updates_ = 0;

  // Steps per training unit: sequence_length when recurrent, else 1.
  int unit_;
  // The on-policy buffer, one row per sample; the rows of a unit are contiguous.
  int64_t size_ = 0;
  std::vector<float> obs_, actions_, logp_, adv_, returns_, values_;
  std::vector<float> keep_;   // recurrent: 0 where a new episode starts inside a unit
  std::vector<float> state_;  // recurrent: each unit's initial state (h, then c)
  // Scratch.
  nn::Matrix x_, a_, v_, dmean_, dmean_kl_, dv_, old_mean_, z_, h0_, c0_, keep_mb_;
  nn::Vector logp_new_, kl_, ls_, dls_, old_ls_, dlogp_vec_, dkl_vec_;
  std::vector<float> dlogp_, dkl_, dvalue_, mb_logp_old_, mb_adv_, mb_ret_, mb_val_, mb_v_;
  std::vector<int> order_;
};

}  // namespace swarm
