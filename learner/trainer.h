// What the training loop needs of an algorithm: take fragments, say when to update, update,
// hand out the policy, and save or restore everything for an exact resume.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/messages.h"
#include "common/rng.h"
#include "idl/checkpoint.pb.h"
#include "idl/train_config.pb.h"

namespace swarm {

// What one Update measured; means are over its minibatches (SAC: its gradient steps), and a
// field an algorithm does not measure stays 0.
struct UpdateStats {
  float policy_loss = 0;         // the policy objective, to be minimised
  float value_loss = 0;          // PPO: the critic's, in the returns' units; SAC: both Q losses
  float entropy = 0;             // PPO: of the Gaussian, in nats; SAC: -mean logp of its samples
  float approx_kl = 0;           // PPO, TPPO: mean (ratio - 1) - log ratio, KL(old || new)
  float clip_fraction = 0;       // PPO: fraction of samples whose ratio left [1-eps, 1+eps]
  float rollback_fraction = 0;   // TPPO: fraction of samples the rollback term acted on
  float alpha = 0;               // SAC: the entropy coefficient after the update
  float explained_variance = 0;  // PPO, TPPO: 1 - Var(R - V) / Var(R), values before the update
  float grad_norm = 0;           // PPO, TPPO: global gradient norm before clipping
  float learning_rate = 0;       // the scheduled learning rate of the update
  int64_t samples = 0;           // samples trained on (SAC: gradient steps x batch)
  int skipped_minibatches = 0;   // non-finite loss or gradient: the weights were kept
};

class Trainer {
 public:
  virtual ~Trainer() = default;
  // Adds a fragment that passed intake validation.
  virtual void Add(const Fragment& fragment) = 0;
  // Whether an update is due.
  virtual bool Ready() const = 0;
  // Updates and bumps the policy version; `progress` in [0, 1] drives the schedule.
  virtual UpdateStats Update(double progress) = 0;
  virtual int64_t version() const = 0;
  virtual int64_t updates() const = 0;
  virtual std::shared_ptr<PolicySnapshot> Snapshot() const = 0;
  virtual void SaveState(CheckpointState* state) const = 0;
  // False (and nothing changed) when the state does not fit this trainer.
  virtual bool LoadState(const CheckpointState& state) = 0;
  // Every parameter, flattened (tests compare them).
  virtual std::vector<float> Weights() const = 0;
};

// A coefficient at `progress` in [0, 1] of the run under config.schedule: `base` when
// CONSTANT, linear from base down to `floor` when LINEAR (nn::ScheduledRate).
float Scheduled(const TrainConfig& config, float base, double progress, float floor = 0);

// A trainer's generator in a checkpoint's rng_state, and back. LoadRng is false, and leaves
// rng alone, unless rng_state holds Rng::kStateWords words.
void SaveRng(const Rng& rng, CheckpointState* state);
bool LoadRng(const CheckpointState& state, Rng* rng);

// PPO or TPPO (PpoTrainer) or SAC (SacTrainer), per config.algorithm.
std::unique_ptr<Trainer> MakeTrainer(const TrainConfig& config, int obs_size, int act_size,
                                     uint64_t seed);

// The policy stored in a checkpoint, as actors would receive it; null when the checkpoint
// does not match its own config.
std::shared_ptr<PolicySnapshot> PolicyFromCheckpoint(const CheckpointState& state);

}  // namespace swarm
