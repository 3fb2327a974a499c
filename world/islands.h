// Island modelling: targets clustered by distance, agents assigned to clusters in balanced
// numbers, either centrally by a minimum-cost assignment with hysteresis (the caller keeps
// the old assignment unless the new one is clearly cheaper) or decentrally, each agent
// choosing from what its neighbours within D_c tell it (DecentralisedAssignment).
// Allocation-free after warm-up.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "world/vec.h"

namespace swarm {

// Single-linkage clusters: targets i and j share a cluster when a chain of targets, each
// closer than `threshold` to the next, joins them. `scratch` holds `targets` ints.
// Writes the cluster of each target, numbered 0.. in order of first appearance, and
// returns the number of clusters.
template <class DistanceFn>
int ClusterTargets(int targets, float threshold, DistanceFn&& distance, std::span<int> cluster,
                   std::span<int> scratch) {
  auto find = [&](int a) {
    while (scratch[a] != a) a = scratch[a] = scratch[scratch[a]];
    return a;
  };
  for (int i = 0; i < targets; ++i) scratch[i] = i;
  for (int i = 0; i < targets; ++i)
    for (int j = i + 1; j < targets; ++j)
      if (distance(i, j) < threshold) scratch[find(i)] = find(j);
  for (int i = 0; i < targets; ++i) cluster[i] = -1;
  int next = 0;
  for (int i = 0; i < targets; ++i) {
    if (cluster[i] >= 0) continue;
    const int root = find(i);
    for (int j = i; j < targets; ++j)
      if (cluster[j] < 0 && find(j) == root) cluster[j] = next;
    ++next;
  }
  return next;
}

// How many agents each cluster gets: proportional to its number of targets, the remainder
// one each to the clusters with the largest fractional share (ties to the lower index).
// Targets labelled -1 (inactive) count for no cluster; with none left every quota is 0.
void ClusterQuotas(int agents, std::span<const int> cluster_of_target, int clusters,
                   std::span<int> quota);

// Minimum-cost assignment of rows to columns of a square cost matrix (Hungarian method,
// shortest augmenting paths, O(n^3)). Keeps its buffers between calls.
class MinCostAssignment {
 public:
  // `cost` is row-major n x n. Returns the column of each row.
  std::span<const int> Solve(std::span<const float> cost, int n);

 private:
  std::vector<double> u_, v_, way_cost_;
  std::vector<int> match_, way_, column_;
  std::vector<char> used_;
};

// Configuration of DecentralisedAssignment (the scenario's `islands` and D_c).
struct DecentralisedParams {
  // Ticks between decision rounds (islands.reassign_period).
  int period = 10;
  // A move to a cheaper cluster with room, or a swap of two agents, must cut the cost by
  // this fraction (islands.hysteresis).
  float hysteresis = 0.2f;
  // D_c: agents at most this far apart hear each other's broadcasts (Table 4: 9).
  float comm_range = 9;
  // An agent whose entry has not been refreshed for more than this many ticks is out of
  // range: still counted where it was last heard of, but it neither takes part in moves nor
  // holds a round up. (In a connected group an entry is refreshed every tick, however far.)
  int silence_ticks = 3;
};

// What every agent knows or measures at one tick; the World passes it every step.
struct IslandObservation {
  // n x T row-major: cost (geodesic distance) from agent a to target j. Only active targets
  // are read.
  std::span<const float> cost;
  // T labels from ClusterTargets; common knowledge, since target positions are. Should be
  // clustered over active targets only (distance infinite to an inactive one).
  std::span<const int> target_cluster;
  int num_clusters = 0;
  // T flags, 0 for a target removed by an event; empty means all active.
  std::span<const uint8_t> active;
  // n positions: who hears whom (within comm_range).
  std::span<const Vec3f> agent_pos;
};

// Decentralised island assignment: each agent picks its target from its own costs and what
// its neighbours within D_c last broadcast, so that the swarm fills every cluster's quota.
//
// Common knowledge: target positions, hence the clusters (ClusterTargets) and the quotas
// (ClusterQuotas over N, the swarm's size, a mission constant). An agent's choice is a
// target id, stable across re-clustering; its cluster is target_cluster[target], and within
// it the agent tracks its nearest target.
//
// Messages. Each agent keeps a table of at most N entries, one per agent it has heard of:
// that agent's target, its cost there, its cheapest other cluster with room and its
// cheapest other cluster (each as a target id and a cost), when it last changed cluster,
// and the tick it wrote the entry (its stamp). Every tick each agent broadcasts its table
// (kEntryBytes per known entry and a header); each agent merges the tables its neighbours
// broadcast the tick before (one tick of latency), keeping the newest stamp per id.
// Assumption: an agent out of range is not forgotten; the others keep its last known
// choice and count it (it exists, it is just not heard). An entry whose stamp has not
// advanced for `silence_ticks` is out of range: in a connected group every entry advances
// every tick, however many hops away its agent is.
//
// Rounds. Every `period` ticks each agent runs the same deterministic greedy over its own
// table, then follows its own outcome:
//   1. balance: agents of over-quota clusters, by increasing switching regret (cost to the
//      cheapest cluster with room minus cost to their own; ties by id), move there while
//      their cluster is over quota and that one under;
//   2. hysteresis: an agent whose cheapest cluster with room is cheaper than its own by the
//      fraction `hysteresis` moves there, by increasing regret, while it has room;
//   3. swaps: for each pair of clusters, agents of one preferring the other are paired by
//      decreasing gain with those of the other preferring the first; a pair swaps when it
//      cuts the pair's cost by `hysteresis`. (When every cluster is at quota, the steady
//      state, no one has room: without swaps the assignment could not follow moving
//      targets.)
// Agents out of range are counted but take no part: they would not hear of the decision.
// And a group acts only for its share: it moves out of a cluster at most the part of the
// excess that its members hold, and into one at most the part of the room that its size is
// of the swarm, rounded down (a lone agent of an over-quota cluster waits to meet others).
// The agent then tracks the nearest target of its cluster and rewrites its entry from its
// current costs and the counts the greedy predicts; entries change only at rounds (and
// re-picks), so that between rounds the tables of a connected group converge to the same
// snapshot. An agent whose target became inactive re-picks at once (its nearest active
// target); the next rounds rebalance.
//
// Consistency. Tables of a group agree only once news has crossed it, which takes as many
// ticks as hops; a group wider than `period` would otherwise act on disagreeing tables,
// overshoot and flip back and forth. So an agent sits a round out unless its table is a
// consistent snapshot: every agent in range stamped after the last cluster change the table
// shows, and no agent newly heard of in the last two ticks. Agents acting at different
// rounds on the same snapshot of choices reach the same outcome (up to costs rewritten in
// between).
class DecentralisedAssignment {
 public:
  // What agent `id` last told about itself (the table of agent a holds one per id).
  struct Entry {
    float cost = 0;            // its cost to its cluster (its target there)
    float room_cost = 0;       // its cost to room_target
    float pref_cost = 0;       // its cost to pref_target
    int32_t stamp = -1;        // the tick it wrote this; -1: never heard of
    int32_t moved = -1;        // the tick it last changed cluster (or picked its first)
    int16_t target = -1;       // the target it tracks
    int16_t room_target = -1;  // nearest target of its cheapest other cluster with room
    int16_t pref_target = -1;  // nearest target of its cheapest other cluster
  };
  // On the wire an entry also names its agent: id, target, room and pref targets (int16),
  // stamp and moved (int32), three costs (float).
  static constexpr int kEntryBytes = 28;
  static constexpr int kHeaderBytes = 4;  // sender id and entry count (int16 each)

  // Message volume and decisions since Reset.
  struct Counters {
    int64_t ticks = 0;
    int64_t agent_ticks = 0;       // agents x ticks
    int64_t messages = 0;          // broadcasts: one per agent and tick
    int64_t entries_sent = 0;      // table entries in those broadcasts
    int64_t bytes_sent = 0;        // headers and entries
    int64_t receptions = 0;        // broadcasts heard (ordered pairs within D_c)
    int64_t entries_received = 0;  // entries in those
    int64_t moves = 0;             // cluster changes decided in rounds
    int64_t repicks = 0;           // re-picks after a target became inactive
    int64_t waits = 0;             // agents that sat a round out, their table not consistent

    double MessagesPerAgentTick() const {
      return agent_ticks ? static_cast<double>(messages) / agent_ticks : 0;
    }
    double EntriesPerAgentTick() const {
      return agent_ticks ? static_cast<double>(entries_sent) / agent_ticks : 0;
    }
    double BytesPerMessage() const {
      return messages ? static_cast<double>(bytes_sent) / messages : 0;
    }
  };

  // Sizes every buffer; empty tables, no choices. Throws std::invalid_argument on sizes out
  // of range (agents and targets in 1..32767).
  void Reset(int agents, int targets);
  // One tick: receive the neighbours' last broadcasts, re-pick where a target became
  // inactive, decide if the tick is a round, broadcast. Does nothing while no target is
  // active. Sizes must match Reset's.
  void Step(const DecentralisedParams& params, const IslandObservation& obs);
  // Steps on the same observation (the swarm gossiping while it holds still, e.g. before
  // take-off) until a round changes nothing, at most `max_ticks`. Returns the ticks run.
  int Settle(const DecentralisedParams& params, const IslandObservation& obs, int max_ticks);

  std::span<const int> agent_target() const { return target_; }
  // target_cluster[agent_target] at the last tick (-1 before the first).
  std::span<const int> agent_cluster() const { return cluster_; }
  // Quotas of the last tick's clusters.
  std::span<const int> quota() const { return {quota_.data(), static_cast<size_t>(clusters_)}; }
  // Agent a's table, indexed by agent id, as broadcast at the last tick.
  std::span<const Entry> table(int agent) const;
  // Cluster changes each agent decided since Reset.
  std::span<const int> switches() const { return switches_; }
  // Moves decided at the last round, and whether a round has changed nothing: no move, no
  // re-pick, no entry changed except in its stamp since the round before.
  int moves_last_round() const { return moves_last_round_; }
  bool settled() const { return settled_; }
  int64_t tick() const { return tick_; }
  const Counters& counters() const { return counters_; }

 private:
  bool Active(int target) const;
  // Nearest active target of `cluster` (any cluster if -1) for agent a, its cost in *best.
  int NearestIn(int a, int cluster, std::span<const float> cost, float* best) const;
  // Rewrites agent a's own entry from its costs and the cluster counts `counts`.
  bool Rewrite(int a, std::span<const float> cost, std::span<const int> counts, bool moved);
  // Whether agent a's table is a consistent snapshot: every agent in range heard of since
  // the last move it knows of, and no agent newly heard of in the last two ticks.
  bool Consistent(int a, const DecentralisedParams& params) const;
  // The parts of a Step: merge what the neighbours broadcast at the tick before (the newest
  // stamp wins); stamp each agent's own entry and re-pick where its target is gone; a round
  // of decisions; count the broadcasts.
  void Receive(const DecentralisedParams& params, const IslandObservation& obs);
  void WriteOwnEntries(const IslandObservation& obs);
  void Round(const DecentralisedParams& params, const IslandObservation& obs);
  void Broadcast();
  // The greedy of a round over agent a's table; fills sim_target_ and counts_.
  void Decide(int a, const DecentralisedParams& params);
  // Its parts: the table's choices and counts, who is in range and the group's shares;
  // then (1) balance, (2) moves to a clearly cheaper cluster with room, (3) swaps.
  void Snapshot(int a, const DecentralisedParams& params, std::span<const Entry> row);
  void Balance(std::span<const Entry> row);
  void MoveToCheaper(std::span<const Entry> row, float hysteresis);
  void Swap(std::span<const Entry> row, float hysteresis);
  // target_cluster of an active target, -1 for an inactive one.
  int ClusterOf(int target) const;
  // Sorts order_[0, m) by key_, ties by agent id.
  void SortByKey(int m);
  // Moves agent k to `target` in Decide's simulation, keeping counts_.
  void Move(int k, int target);

  int n_ = 0, t_ = 0, clusters_ = 0;
  int64_t tick_ = 0;
  int cur_ = 0;  // tables_[cur_] holds the last broadcasts
  std::vector<Entry> tables_[2];
  std::vector<int> target_, cluster_, switches_;
  std::span<const uint8_t> active_;  // valid within Step
  std::vector<int> label_, quota_;   // cluster of each target (-1 inactive), quotas
  std::vector<int> counts_, sim_target_, order_;
  std::vector<int> shed_, admit_;  // per cluster: moves out and in this agent's group may make
  std::vector<float> key_;
  std::vector<uint8_t> fixed_;    // out of range: takes no part in moves
  std::vector<int64_t> learned_;  // the tick each agent last heard of a new agent
  std::vector<int32_t> heard_;    // n x n: the tick agent a last got a newer entry of k
  std::vector<float> best_cost_;  // per cluster, for Rewrite
  std::vector<int> best_target_;
  int moves_last_round_ = 0, repicks_since_round_ = 0;
  int64_t changes_since_round_ = 0;
  bool settled_ = false;
  Counters counters_;
};

}  // namespace swarm
