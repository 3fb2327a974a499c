// An actor: its worlds, batched policy inference for all their agents, and trajectory
// fragments published through a Transport. Runs as a thread of the learner
// (--local-actors) or, later, as its own process over DDS.
#pragma once

#include <atomic>
#include <cstdint>

#include "common/policy.h"
#include "common/transport.h"
#include "idl/scenario.pb.h"
#include "idl/train_config.pb.h"
#include "world/batch.h"

namespace swarm {

class Actor {
 public:
  // `incarnation` identifies this actor in its fragments; `seed` drives its worlds and its
  // action noise.
  Actor(const Scenario& scenario, const TrainConfig& config, uint64_t incarnation, uint64_t seed,
        Transport* transport);

  // Loops until `stop` is set or the transport closes: waits for a policy, then steps its
  // worlds and publishes one fragment of `time_horizon` steps after another. In synchronous
  // mode each fragment waits for the policy version after the previous fragment's.
  void Run(const std::atomic<bool>& stop);

  int64_t steps() const { return steps_; }

 private:
  TrainConfig config_;
  uint64_t incarnation_;
  Rng rng_;
  Transport* transport_;
  WorldBatch batch_;
  GaussianPolicy policy_;
  int64_t steps_ = 0;
};

}  // namespace swarm
