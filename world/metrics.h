// Per-episode metrics of a world: how well the swarm surrounds its targets, collisions,
// exits, the communication graph at the end, and the mean of each reward term.
#pragma once

#include <string>
#include <vector>

#include "world/world.h"

namespace swarm {

struct EpisodeResult {
  int episode = 0;
  int steps = 0;
  // Agents within [D_s, D_c] (Euclidean) of their assigned target, averaged over the last
  // 100 steps.
  double surround_fraction = 0;
  // The rest of the agents, over the same steps: closer than D_s to their target, and
  // farther than D_c (too_close + surround + too_far = 1).
  double too_close_fraction = 0, too_far_fraction = 0;
  // First step at which at least 80% of the agents surround; -1 if never.
  int first_surround_step = -1;
  int64_t obstacle_collisions = 0, agent_collisions = 0, exits = 0;
  // Every 50 steps: the step and the agent counts of the communication-graph components,
  // largest first.
  std::vector<std::vector<int>> component_timeline;
  int components_end = 0;
  std::vector<int> component_sizes_end;
  std::vector<int> agents_per_target_end;
  double navigation = 0, organisation = 0, safety = 0, swarm = 0, multi_swarm = 0, penalty = 0;
  int64_t spawn_failures = 0;

  std::string ToJson() const;
};

// Fractions of agents closer than D_s to their assigned target now, within [D_s, D_c]
// (surrounding it), and farther than D_c.
struct SurroundShares {
  double too_close = 0, surround = 0, too_far = 0;
};
SurroundShares SurroundSharesOf(const World& world);
// SurroundSharesOf(world).surround.
double SurroundFraction(const World& world);

class EpisodeMetrics {
 public:
  void Begin(const World& world, int episode);
  // Call after every Step().
  void Record(const World& world);
  EpisodeResult Finish(const World& world) const;

 private:
  EpisodeResult r_;
  std::vector<SurroundShares> surround_;
  int64_t spawn_failures_start_ = 0;
};

}  // namespace swarm
