// Per-episode metrics of a world: how well the swarm surrounds its targets, collisions,
// exits, speed, the communication graph against the target clusters, and the mean of each
// reward term.
#pragma once

#include <string>
#include <vector>

#include "world/world.h"

namespace swarm {

// How the swarm answered one scenario event (Scenario.events).
struct EventResponse {
  int step = 0;  // when it fired
  // Until the next event fires (or the episode ends): steps after it until fewer than 80% of the
  // agents surround (-1: never), and until they surround again after that (0: the swarm never lost
  // its targets; -1: it did not get them back). The same for the components of the
  // communication graph against the target clusters: until they differ (a split or a merge
  // is due), and until they are equal again.
  int lost_steps = -1, resurround_steps = 0;
  int ungrouped_steps = -1, regroup_steps = 0;
  // Means over the same span: surround fraction and Euclidean distance of an agent to its
  // assigned target.
  double surround = 0, target_distance = 0;
};

struct EpisodeResult {
  int episode = 0;
  int steps = 0;
  int agents = 0;
  // Agents within [D_s, D_c] (Euclidean) of their assigned target, averaged over the last
  // 100 steps.
  double surround_fraction = 0;
  // The rest of the agents, over the same steps: closer than D_s to their target, and
  // farther than D_c (too_close + surround + too_far = 1).
  double too_close_fraction = 0, too_far_fraction = 0;
  // First step at which at least 80% of the agents surround; -1 if never.
  int first_surround_step = -1;
  int64_t obstacle_collisions = 0, agent_collisions = 0, exits = 0;
  // The two collision counts divided by the number of agents: per agent-episode.
  double obstacle_collisions_per_agent = 0, agent_collisions_per_agent = 0;
  // Mean |v| over agents and steps.
  double mean_speed = 0;
  // Mean Euclidean distance of an agent to its assigned target, over agents and steps.
  double mean_target_distance = 0;
  // Mean height of an agent above its assigned target (negative: below), over agents and
  // steps: how gravity shows.
  double mean_z_offset = 0;
  // The decentralised island assignment's traffic over the episode (0 with the central one):
  // broadcasts per agent-step, table entries per broadcast and bytes per broadcast.
  double island_messages_per_agent_step = 0, island_entries_per_message = 0;
  double island_bytes_per_message = 0;
  // One per scenario event that fired, in order.
  std::vector<EventResponse> events;
  // Communication-graph components and target clusters, averaged over the last 100 steps
  // (one component per cluster is the paper's sub-swarm per cluster), and the fraction of
  // all steps at which the two numbers are equal.
  double components_last100 = 0, clusters_last100 = 0;
  double components_match_fraction = 0;
  // Every 50 steps: the step and the agent counts of the communication-graph components,
  // largest first.
  std::vector<std::vector<int>> component_timeline;
  int components_end = 0;
  std::vector<int> component_sizes_end;
  std::vector<int> agents_per_target_end;
  double navigation = 0, organisation = 0, safety = 0, swarm = 0, multi_swarm = 0, penalty = 0;
  double closing = 0;  // ClosingDanger, not in the paper: the reward loses closing_weight times it
  int64_t spawn_failures = 0;

  std::string ToJson() const;
};

class EpisodeMetrics {
 public:
  void Begin(const World& world, int episode);
  // Call after every Step().
  void Record(const World& world);
  EpisodeResult Finish(const World& world) const;

 private:
  // The responses to the scenario events, given this step's surround fraction and mean
  // distance to the assigned targets.
  void RecordEvents(const World& world, double surround, double distance);

  // What Finish averages over the last 100 steps.
  struct Tail {
    SurroundShares shares;
    int components = 0, clusters = 0;
  };

  EpisodeResult r_;
  std::vector<Tail> tail_;
  double speed_sum_ = 0, distance_sum_ = 0, z_sum_ = 0;  // of the per-step means over agents
  int open_event_ = 0;  // the first response of the last events to fire (they share a span)
  int span_steps_ = 0;  // steps since they fired
  int64_t matching_steps_ = 0;
  int64_t spawn_failures_start_ = 0;
  DecentralisedAssignment::Counters islands_start_;
};

}  // namespace swarm
