// What flies a world in the tools (swarm_sim, swarm_eval): the scripted controller or a
// learner checkpoint's policy with deterministic actions, and one episode played with it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "common/messages.h"
#include "common/policy.h"
#include "common/rng.h"
#include "idl/scenario.pb.h"
#include "idl/train_config.pb.h"
#include "world/metrics.h"
#include "world/world.h"

namespace swarm {

// A checkpoint's policy, read once; every world that flies it shares it, read-only.
struct CheckpointPolicy {
  std::string path;
  TrainConfig config;
  Scenario scenario;  // the one it was trained on: its observation layout is the policy's
  std::shared_ptr<const PolicySnapshot> snapshot;
  int64_t steps = 0;    // agent-steps the run had consumed when it wrote the checkpoint
  int64_t updates = 0;  // learner updates by then
};

// Reads the checkpoint at `path`. Throws CheckpointError naming the file when it cannot be
// read or its weights do not fit its own config.
CheckpointPolicy ReadCheckpointPolicy(const std::string& path);

// The checkpoint's network with its weights, for observations of `obs_size` floats (its own
// scenario's, or one ObservationMismatch finds equal); `rng` initialises it before the weights
// replace it. Throws CheckpointError naming the file when the weights do not fit.
std::unique_ptr<GaussianPolicy> MakePolicy(const CheckpointPolicy& policy, int obs_size, Rng* rng);

// "" when `policy` observes `scenario` the way it was trained to; otherwise every block of
// the observation whose width differs: "checkpoint P expects 18 ToF readings (tof block
// width 18), scenario S gives 12 (tof block width 12); expects ...".
std::string ObservationMismatch(const CheckpointPolicy& policy, const Scenario& scenario);

// Writes one action per agent for a world, episode after episode.
class Controller {
 public:
  // The scripted controller when `policy` is null, else the policy (which must outlive
  // this), for worlds like `world`. Throws std::runtime_error with ObservationMismatch's
  // words when the policy cannot observe `world`.
  Controller(const CheckpointPolicy* policy, const World& world);

  bool scripted() const { return policy_ == nullptr; }
  // "scripted", or the checkpoint's path.
  std::string name() const;
  // A new episode: a recurrent policy's memory starts empty.
  void Begin(int agents);
  // `obs` holds the world's observations (World::Observe, or what Step wrote).
  void Act(const World& world, std::span<const float> obs, std::span<float> actions);

  // Sees every Act's observations and the actions it wrote, row after row (swarm_sim
  // --policy-io records them).
  using ActObserver =
      std::function<void(const World&, std::span<const float> obs, std::span<const float> actions)>;
  void set_act_observer(ActObserver observer) { observer_ = std::move(observer); }

 private:
  const CheckpointPolicy* checkpoint_;
  Rng rng_;  // initialises the network before the checkpoint's weights replace it
  std::unique_ptr<GaussianPolicy> policy_;
  std::vector<float> logp_;
  ActObserver observer_;
};

// Plays one episode of `world` from where it stands (call world->Reset() between
// episodes); `each_step`, when set, sees the world after every step.
EpisodeResult PlayEpisode(World* world, Controller* controller, int episode,
                          const std::function<void(const World&)>& each_step = {});

}  // namespace swarm
