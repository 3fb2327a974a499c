// Every world of a process stepped as one batch: one contiguous observation matrix
// (total agents x obs_size), one reward vector and one done flag per world. Worlds whose
// episode ends are reset in place; their rows then hold the new episode's first
// observation. Step() allocates nothing, except inside those resets (new obstacles).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "common/env.h"
#include "world/world.h"

namespace swarm {

class WorldBatch : public VectorEnv {
 public:
  // World w is seeded with seed + w (EnvPool's convention).
  WorldBatch(const Scenario& scenario, int num_worlds, uint64_t seed);

  int num_worlds() const override { return static_cast<int>(worlds_.size()); }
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
  World& world(int w) { return *worlds_[w]; }
  const World& world(int w) const { return *worlds_[w]; }

 private:
  int agents_ = 0, obs_size_ = 0;
  std::vector<std::unique_ptr<World>> worlds_;
  std::vector<float> obs_, final_obs_, rewards_;
  std::vector<uint8_t> dones_;
};

}  // namespace swarm
