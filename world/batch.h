// Every world of a process stepped as one batch: one contiguous observation matrix
// (total agents x obs_size), one reward vector and one done flag per world. Worlds whose
// episode ends are reset in place; their rows then hold the new episode's first
// observation. Step() allocates nothing, except inside those resets (new obstacles).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "common/env.h"
#include "common/rng.h"
#include "world/world.h"

namespace swarm {

class WorldBatch : public VectorEnv {
 public:
  // World w is seeded with seed + w (EnvPool's convention). With a training mixture
  // (Scenario.mixture, MixtureMembers in world/scenario.h), world w starts in the w-th
  // member (mod their number) of those drawn at progress 0 and draws its next member
  // uniformly, from those of the current progress (SetProgress; MixtureStage), at every
  // reset; its copy of member m is built the first time it is drawn, seeded with
  // seed + w + num_worlds * m, and kept for its later episodes there.
  WorldBatch(const Scenario& scenario, int num_worlds, uint64_t seed);

  int num_worlds() const override { return static_cast<int>(slots_.size()); }
  int agents_per_world() const override { return agents_; }
  int obs_size() const override { return obs_size_; }
  int act_size() const override { return 3; }

  // `actions` holds total_agents() * 3 values, world by world, agent by agent.
  void Step(std::span<const float> actions) override;

  std::span<const float> observations() const override { return obs_; }
  std::span<const float> rewards() const override { return rewards_; }
  // 1 for each world whose episode ended in the last Step() (and was reset).
  std::span<const uint8_t> dones() const override { return dones_; }
  // For a world whose episode ended in the last Step(): its agents' last observations
  // before the reset (same layout as observations(); other worlds' rows are stale).
  std::span<const float> final_observations() const override { return final_obs_; }
  // The members drawn from the next reset on: those of this progress's stage. A world that
  // has not stepped in its episode yet and flies a member outside it draws again now.
  void SetProgress(float progress) override;
  // World w's current world, and the mixture member it flies (0 without a mixture).
  World& world(int w) { return *slots_[w].copies[slots_[w].member]; }
  const World& world(int w) const { return *slots_[w].copies[slots_[w].member]; }
  int member(int w) const { return slots_[w].member; }
  // Sees world w after each of its steps in Step(), before the reset that ends its episode
  // (done): what measures episodes (the Python module's EpisodeMetrics) needs their last step.
  using StepObserver = std::function<void(int w, const World& world, bool done)>;
  void set_step_observer(StepObserver observer) { observer_ = std::move(observer); }

 private:
  // One world of the batch: its copy of each mixture member drawn so far.
  struct Slot {
    std::vector<std::unique_ptr<World>> copies;
    int member = 0;
  };
  // Ends world w's episode: the next member's world, reset.
  void NextEpisode(int w);
  // World w's copy of member m, new (already reset), seeded seed + w + num_worlds * m.
  std::unique_ptr<World> Build(int w, int m) const;
  // World w's rows of the observation matrix.
  std::span<float> ObsOf(int w);

  int agents_ = 0, obs_size_ = 0;
  uint64_t seed_ = 0;
  std::vector<Scenario> members_;
  float progress_ = 0;
  std::vector<int> stage_;  // MixtureStage(members_, progress_)
  std::vector<Slot> slots_;
  Rng rng_;
  std::vector<float> obs_, final_obs_, rewards_;
  std::vector<uint8_t> dones_;
  StepObserver observer_;
};

}  // namespace swarm
