// What the training loop needs of an algorithm: take fragments, say when to update, update,
// hand out the policy, and save or restore everything for an exact resume.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/rng.h"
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
