// What an actor steps: a batch of environments, all their agents in one observation matrix
// (total agents x obs_size), one reward per agent and one done flag per environment. The
// drone worlds (world/batch.h) in training; small synthetic tasks in tests.
#pragma once

#include <cstdint>
#include <span>

namespace swarm {

class VectorEnv {
 public:
  virtual ~VectorEnv() = default;
  virtual int num_worlds() const = 0;
  virtual int agents_per_world() const = 0;
  int total_agents() const { return agents_per_world() * num_worlds(); }
  virtual int obs_size() const = 0;
  virtual int act_size() const = 0;
  // `actions` holds total_agents() * act_size() values, world by world, agent by agent.
  // Environments whose episode ends are reset in place.
  virtual void Step(std::span<const float> actions) = 0;
  virtual std::span<const float> observations() const = 0;
  virtual std::span<const float> rewards() const = 0;
  // 1 for each environment whose episode ended in the last Step() (and was reset).
  virtual std::span<const uint8_t> dones() const = 0;
  // For an environment whose episode ended in the last Step(): its agents' last
  // observations before the reset (same layout as observations()). Episodes end only at a
  // time limit, so learners bootstrap from these.
  virtual std::span<const float> final_observations() const = 0;
  // How far training has come (PolicySnapshot::progress, 0-1): environments whose next
  // episodes depend on it (a training mixture with stages, world/batch.h) draw them by it.
  virtual void SetProgress(float /*progress*/) {}
};

}  // namespace swarm
