// An actor: its environments (the scenario's worlds), batched policy inference for all their
// agents, and trajectory fragments published through an ActorChannel. Runs as a thread of the
// learner (--local-actors, actor/local_actors.h) or as its own process over DDS (swarm_actor).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>

#include "common/channel.h"
#include "common/env.h"
#include "common/policy.h"
#include "idl/scenario.pb.h"
#include "idl/train_config.pb.h"

namespace swarm {

// Steps per fragment for `agents` agents: enough for `samples` agent-steps (the learner's
// PolicySnapshot::fragment_samples; 0: its whole buffer), rounded up, at most time_horizon;
// a multiple of network.sequence_length for a recurrent policy.
int FragmentSteps(const TrainConfig& config, int agents, int64_t samples = 0);

class Actor {
 public:
  // The longest an asynchronous actor waits for a new version (see Run).
  static constexpr std::chrono::milliseconds kStallWait{1000};

  // `incarnation` identifies this actor in its fragments; `seed` drives its worlds
  // (config.envs_per_actor() of the scenario) and its action noise.
  Actor(const Scenario& scenario, const TrainConfig& config, uint64_t incarnation, uint64_t seed,
        ActorChannel* channel);
  // The same over any batch of environments.
  Actor(std::unique_ptr<VectorEnv> env, const TrainConfig& config, uint64_t incarnation,
        uint64_t seed, ActorChannel* channel);

  // Loops until `stop` is set or the channel closes: waits for a policy, then steps its
  // worlds and publishes one fragment of `time_horizon` steps after another. In synchronous
  // mode each fragment waits for the policy version after the previous fragment's; otherwise
  // after max_policy_lag + 1 fragments on one version the actor waits for the next, for
  // kStallWait at most.
  // A recurrent policy's fragments hold a whole number of sequences (network.
  // sequence_length steps each) and the state that entered each sequence's first step.
  void Run(const std::atomic<bool>& stop);

  // For heartbeats, read from any thread.
  ActorStatus Status() const;
  // Times it began to wait for a new version after max_policy_lag + 1 fragments on one.
  int64_t waits() const { return waits_; }
  int envs() const { return env_->num_worlds(); }
  int agents() const { return env_->total_agents(); }

 private:
  // The policy for the next fragment (see Run); null once the channel is closed.
  std::shared_ptr<const PolicySnapshot> NextPolicy(std::shared_ptr<const PolicySnapshot> policy,
                                                   bool first_fragment, int64_t* on_version);
  // Steps the worlds for one fragment of `steps` steps under `policy`.
  void Collect(const PolicySnapshot& policy, int steps, uint64_t sequence,
               const std::atomic<bool>& stop, Fragment* f);

  TrainConfig config_;
  uint64_t incarnation_;
  Rng rng_;
  ActorChannel* channel_;
  std::unique_ptr<VectorEnv> env_;
  GaussianPolicy policy_;
  std::vector<float> episode_return_;  // per world, of the episode under way
  std::atomic<int64_t> steps_{0}, policy_version_{-1}, fragments_{0}, waits_{0};
};

}  // namespace swarm
