#include "world/islands.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace swarm {

void ClusterQuotas(int agents, std::span<const int> cluster_of_target, int clusters,
                   std::span<int> quota) {
  int targets = 0;
  for (int t : cluster_of_target) targets += t >= 0;
  if (targets == 0) {
    for (int c = 0; c < clusters; ++c) quota[c] = 0;
    return;
  }
  int given = 0;
  for (int c = 0; c < clusters; ++c) {
    int size = 0;
    for (int t : cluster_of_target) size += t == c;
    quota[c] = agents * size / targets;
    given += quota[c];
  }
  // Remainders: agents * size mod targets, largest first; each cluster gets at most one.
  while (given < agents) {
    int best = -1, best_rem = -1;
    for (int c = 0; c < clusters; ++c) {
      int size = 0;
      for (int t : cluster_of_target) size += t == c;
      const int rem = agents * size - quota[c] * targets;
      if (rem > 0 && rem > best_rem) best = c, best_rem = rem;
    }
    if (best < 0) best = 0;
    ++quota[best];
    ++given;
  }
}

std::span<const int> MinCostAssignment::Solve(std::span<const float> cost, int n) {
  const double inf = std::numeric_limits<double>::infinity();
  u_.assign(n + 1, 0);
  v_.assign(n + 1, 0);
  way_cost_.resize(n + 1);
  match_.assign(n + 1, 0);
  way_.assign(n + 1, 0);
  used_.resize(n + 1);
  column_.resize(n);
  for (int i = 1; i <= n; ++i) {
    match_[0] = i;
    int j0 = 0;
    std::fill(way_cost_.begin(), way_cost_.end(), inf);
    std::fill(used_.begin(), used_.end(), 0);
    do {
      used_[j0] = 1;
      const int i0 = match_[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used_[j]) continue;
        const double c = cost[(i0 - 1) * n + (j - 1)] - u_[i0] - v_[j];
        if (c < way_cost_[j]) way_cost_[j] = c, way_[j] = j0;
        if (way_cost_[j] < delta) delta = way_cost_[j], j1 = j;
      }
      for (int j = 0; j <= n; ++j) {
        if (used_[j]) {
          u_[match_[j]] += delta;
          v_[j] -= delta;
        } else {
          way_cost_[j] -= delta;
        }
      }
      j0 = j1;
    } while (match_[j0] != 0);
    do {
      const int j1 = way_[j0];
      match_[j0] = match_[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  for (int j = 1; j <= n; ++j) column_[match_[j] - 1] = j - 1;
  return column_;
}

namespace {

// Everything an entry says except when it was said.
bool SameContent(const DecentralisedAssignment::Entry& x, const DecentralisedAssignment::Entry& y) {
  return x.moved == y.moved && x.target == y.target && x.room_target == y.room_target &&
         x.pref_target == y.pref_target && x.cost == y.cost && x.room_cost == y.room_cost &&
         x.pref_cost == y.pref_cost;
}

}  // namespace

void DecentralisedAssignment::Reset(int agents, int targets) {
  constexpr int kMax = std::numeric_limits<int16_t>::max();
  if (agents < 1 || agents > kMax || targets < 1 || targets > kMax)
    throw std::invalid_argument("DecentralisedAssignment: agents and targets must be in 1..32767");
  n_ = agents;
  t_ = targets;
  clusters_ = 0;
  tick_ = 0;
  cur_ = 0;
  for (std::vector<Entry>& t : tables_) t.assign(static_cast<size_t>(n_) * n_, Entry{});
  target_.assign(n_, -1);
  cluster_.assign(n_, -1);
  switches_.assign(n_, 0);
  label_.assign(t_, -1);
  quota_.assign(t_, 0);
  counts_.assign(t_, 0);
  shed_.assign(t_, 0);
  admit_.assign(t_, 0);
  sim_target_.assign(n_, -1);
  order_.assign(n_, 0);
  key_.assign(n_, 0);
  learned_.assign(n_, std::numeric_limits<int32_t>::min());
  heard_.assign(static_cast<size_t>(n_) * n_, std::numeric_limits<int32_t>::min());
  fixed_.assign(n_, 0);
  best_cost_.assign(t_, 0);
  best_target_.assign(t_, -1);
  moves_last_round_ = 0;
  repicks_since_round_ = 0;
  changes_since_round_ = 0;
  settled_ = false;
  counters_ = {};
}

std::span<const DecentralisedAssignment::Entry> DecentralisedAssignment::table(int agent) const {
  return std::span<const Entry>(tables_[cur_]).subspan(static_cast<size_t>(agent) * n_, n_);
}

bool DecentralisedAssignment::Active(int target) const {
  return target >= 0 && (active_.empty() || active_[target] != 0);
}

int DecentralisedAssignment::NearestIn(int a, int cluster, std::span<const float> cost,
                                       float* best) const {
  int nearest = -1;
  for (int j = 0; j < t_; ++j) {
    if (label_[j] < 0 || (cluster >= 0 && label_[j] != cluster)) continue;
    const float c = cost[static_cast<size_t>(a) * t_ + j];
    if (nearest < 0 || c < *best) nearest = j, *best = c;
  }
  return nearest;
}

bool DecentralisedAssignment::Rewrite(int a, std::span<const float> cost,
                                      std::span<const int> counts, bool moved) {
  const float inf = std::numeric_limits<float>::infinity();
  for (int c = 0; c < clusters_; ++c) best_cost_[c] = inf, best_target_[c] = -1;
  for (int j = 0; j < t_; ++j) {
    const int c = label_[j];
    const float d = cost[static_cast<size_t>(a) * t_ + j];
    if (c >= 0 && d < best_cost_[c]) best_cost_[c] = d, best_target_[c] = j;
  }
  const int own = label_[target_[a]];
  int pref = -1, room = -1;
  for (int c = 0; c < clusters_; ++c) {
    if (c == own || best_target_[c] < 0) continue;
    if (pref < 0 || best_cost_[c] < best_cost_[pref]) pref = c;
    if (counts[c] < quota_[c] && (room < 0 || best_cost_[c] < best_cost_[room])) room = c;
  }
  Entry& e = tables_[1 - cur_][static_cast<size_t>(a) * n_ + a];
  Entry w;
  w.stamp = static_cast<int32_t>(tick_);
  w.moved = moved || e.stamp < 0 ? w.stamp : e.moved;
  w.target = static_cast<int16_t>(target_[a]);
  w.cost = cost[static_cast<size_t>(a) * t_ + target_[a]];
  if (pref >= 0)
    w.pref_target = static_cast<int16_t>(best_target_[pref]), w.pref_cost = best_cost_[pref];
  if (room >= 0)
    w.room_target = static_cast<int16_t>(best_target_[room]), w.room_cost = best_cost_[room];
  const bool changed = e.stamp < 0 || !SameContent(e, w);
  e = w;
  return changed;
}

bool DecentralisedAssignment::Consistent(int a, const DecentralisedParams& params) const {
  const Entry* row = &tables_[1 - cur_][static_cast<size_t>(a) * n_];
  const int32_t* heard = &heard_[static_cast<size_t>(a) * n_];
  const int64_t heard_since = tick_ - params.silence_ticks;
  int64_t last_move = -1, oldest = tick_;
  for (int k = 0; k < n_; ++k) {
    if (heard[k] < heard_since) continue;  // unknown, or out of range
    last_move = std::max<int64_t>(last_move, row[k].moved);
    oldest = std::min<int64_t>(oldest, row[k].stamp);
  }
  return oldest >= last_move && learned_[a] < tick_ - 1;
}

void DecentralisedAssignment::Move(int k, int target) {
  const int from = label_[sim_target_[k]], to = label_[target];
  --counts_[from];
  ++counts_[to];
  sim_target_[k] = target;
}

int DecentralisedAssignment::ClusterOf(int target) const {
  return Active(target) ? label_[target] : -1;
}

void DecentralisedAssignment::SortByKey(int m) {
  std::sort(order_.begin(), order_.begin() + m,
            [&](int i, int j) { return key_[i] < key_[j] || (key_[i] == key_[j] && i < j); });
}

void DecentralisedAssignment::Decide(int a, const DecentralisedParams& params) {
  const std::span<const Entry> row =
      std::span<const Entry>(tables_[1 - cur_]).subspan(static_cast<size_t>(a) * n_, n_);
  Snapshot(a, params, row);
  Balance(row);
  MoveToCheaper(row, params.hysteresis);
  Swap(row, params.hysteresis);
}

void DecentralisedAssignment::Snapshot(int a, const DecentralisedParams& params,
                                       std::span<const Entry> row) {
  for (int c = 0; c < clusters_; ++c) counts_[c] = 0;
  for (int k = 0; k < n_; ++k) {
    const Entry& e = row[k];
    sim_target_[k] = e.stamp >= 0 && ClusterOf(e.target) >= 0 ? e.target : -1;
    if (sim_target_[k] >= 0) ++counts_[label_[e.target]];
  }
  // An agent out of range is counted where it was last heard of, but it takes no part in
  // moves: it would not hear of them.
  const int32_t* heard = &heard_[static_cast<size_t>(a) * n_];
  const int64_t heard_since = tick_ - params.silence_ticks;
  int known = 0, in_range = 0;
  for (int c = 0; c < clusters_; ++c) shed_[c] = 0;
  for (int k = 0; k < n_; ++k) {
    fixed_[k] = heard[k] < heard_since;
    if (sim_target_[k] < 0) continue;
    ++known;
    if (!fixed_[k]) ++in_range, ++shed_[label_[sim_target_[k]]];
  }
  // What this agent's group may do: the share of a cluster's excess that its members in range
  // hold, and the share of a cluster's room that the group's size is of the swarm, rounded
  // down, so that groups that cannot hear each other never move more than is missing (a lone
  // agent of a large over-quota cluster does not move: it waits until it meets the others).
  for (int c = 0; c < clusters_; ++c) {
    const int excess = std::max(0, counts_[c] - quota_[c]);
    const int room = std::max(0, quota_[c] - counts_[c]);
    shed_[c] = shed_[c] == counts_[c] ? excess : excess * shed_[c] / std::max(1, counts_[c]);
    admit_[c] = in_range == known ? room : room * in_range / std::max(1, known);
  }
}

void DecentralisedAssignment::Balance(std::span<const Entry> row) {
  // 1. The excess of over-quota clusters, smallest switching regret first.
  int m = 0;
  for (int k = 0; k < n_; ++k) {
    if (sim_target_[k] < 0 || fixed_[k]) continue;
    const int c = label_[sim_target_[k]], d = ClusterOf(row[k].room_target);
    if (counts_[c] > quota_[c] && d >= 0 && d != c) {
      order_[m++] = k;
      key_[k] = row[k].room_cost - row[k].cost;
    }
  }
  SortByKey(m);
  for (int i = 0; i < m; ++i) {
    const int k = order_[i], c = label_[sim_target_[k]], d = label_[row[k].room_target];
    if (shed_[c] > 0 && admit_[d] > 0) {
      Move(k, row[k].room_target);
      --shed_[c], --admit_[d];
    }
  }
}

void DecentralisedAssignment::MoveToCheaper(std::span<const Entry> row, float hysteresis) {
  // 2. Hysteresis: to a cluster with room that is clearly cheaper.
  int m = 0;
  for (int k = 0; k < n_; ++k) {
    if (sim_target_[k] < 0 || fixed_[k] || sim_target_[k] != row[k].target) continue;
    const int c = label_[sim_target_[k]], d = ClusterOf(row[k].room_target);
    if (d >= 0 && d != c && row[k].room_cost < (1 - hysteresis) * row[k].cost) {
      order_[m++] = k;
      key_[k] = row[k].room_cost - row[k].cost;
    }
  }
  SortByKey(m);
  for (int i = 0; i < m; ++i) {
    const int k = order_[i], d = label_[row[k].room_target];
    if (admit_[d] > 0) {
      Move(k, row[k].room_target);
      --admit_[d];
    }
  }
}

void DecentralisedAssignment::Swap(std::span<const Entry> row, float hysteresis) {
  // 3. Swaps between two clusters each of whose agents prefers the other's, largest gains
  // paired first.
  int m = 0;
  for (int k = 0; k < n_; ++k) {
    if (sim_target_[k] < 0 || fixed_[k] || sim_target_[k] != row[k].target) continue;
    const int c = label_[sim_target_[k]], d = ClusterOf(row[k].pref_target);
    if (d >= 0 && d != c) {
      order_[m++] = k;
      key_[k] = row[k].cost - row[k].pref_cost;
    }
  }
  auto from = [&](int k) { return label_[sim_target_[k]]; };
  auto to = [&](int k) { return label_[row[k].pref_target]; };
  auto pair_lo = [&](int k) { return std::min(from(k), to(k)); };
  auto pair_hi = [&](int k) { return std::max(from(k), to(k)); };
  std::sort(order_.begin(), order_.begin() + m, [&](int i, int j) {
    if (pair_lo(i) != pair_lo(j)) return pair_lo(i) < pair_lo(j);
    if (pair_hi(i) != pair_hi(j)) return pair_hi(i) < pair_hi(j);
    if (from(i) != from(j)) return from(i) < from(j);
    return key_[i] > key_[j] || (key_[i] == key_[j] && i < j);
  });
  for (int begin = 0; begin < m;) {
    int end = begin, split = begin;
    while (end < m && pair_lo(order_[end]) == pair_lo(order_[begin]) &&
           pair_hi(order_[end]) == pair_hi(order_[begin]))
      ++end;
    while (split < end && from(order_[split]) == pair_lo(order_[begin])) ++split;
    for (int i = begin, j = split; i < split && j < end; ++i, ++j) {
      const int k1 = order_[i], k2 = order_[j];
      if (key_[k1] + key_[k2] <= hysteresis * (row[k1].cost + row[k2].cost)) break;
      sim_target_[k1] = row[k1].pref_target;
      sim_target_[k2] = row[k2].pref_target;
    }
    begin = end;
  }
}

void DecentralisedAssignment::Step(const DecentralisedParams& params,
                                   const IslandObservation& obs) {
  active_ = obs.active;
  clusters_ = obs.num_clusters;
  int live = 0;
  for (int j = 0; j < t_; ++j) {
    label_[j] = Active(j) ? obs.target_cluster[j] : -1;
    live += label_[j] >= 0;
  }
  if (live == 0) return;
  ClusterQuotas(n_, label_, clusters_, quota_);
  Receive(params, obs);
  WriteOwnEntries(obs);
  if (tick_ % params.period == 0) Round(params, obs);
  Broadcast();
  ++counters_.ticks;
  counters_.agent_ticks += n_;
  cur_ = 1 - cur_;
  ++tick_;
}

void DecentralisedAssignment::Receive(const DecentralisedParams& params,
                                      const IslandObservation& obs) {
  const std::vector<Entry>& sent = tables_[cur_];
  std::vector<Entry>& table = tables_[1 - cur_];
  const size_t n = n_;
  const float range2 = params.comm_range * params.comm_range;
  for (int a = 0; a < n_; ++a) {
    Entry* row = &table[a * n];
    std::copy_n(&sent[a * n], n, row);
    for (int b = 0; b < n_; ++b) {
      const Vec3f d = obs.agent_pos[a] - obs.agent_pos[b];
      if (b == a || Dot(d, d) > range2) continue;
      ++counters_.receptions;
      const Entry* heard = &sent[b * n];
      for (size_t k = 0; k < n; ++k) {
        if (heard[k].stamp < 0) continue;
        ++counters_.entries_received;
        if (heard[k].stamp <= row[k].stamp) continue;
        if (row[k].stamp < 0) learned_[a] = tick_;
        heard_[a * n + k] = static_cast<int32_t>(tick_);
        changes_since_round_ += row[k].stamp < 0 || !SameContent(row[k], heard[k]);
        row[k] = heard[k];
      }
    }
  }
}

void DecentralisedAssignment::WriteOwnEntries(const IslandObservation& obs) {
  std::vector<Entry>& table = tables_[1 - cur_];
  const size_t n = n_;
  // Own entries; an agent whose target is gone (or that has none yet) picks the nearest.
  for (int a = 0; a < n_; ++a) {
    Entry& own = table[a * n + a];
    own.stamp = static_cast<int32_t>(tick_);
    heard_[a * n + a] = own.stamp;
    if (Active(target_[a]) && label_[target_[a]] >= 0) continue;
    float best = 0;
    if (target_[a] >= 0) ++counters_.repicks, ++repicks_since_round_;
    target_[a] = NearestIn(a, -1, obs.cost, &best);
    own.target = static_cast<int16_t>(target_[a]);
    for (int c = 0; c < clusters_; ++c) counts_[c] = 0;
    for (size_t k = 0; k < n; ++k) {
      const int j = table[a * n + k].target;
      if (table[a * n + k].stamp >= 0 && Active(j) && label_[j] >= 0) ++counts_[label_[j]];
    }
    changes_since_round_ += Rewrite(a, obs.cost, counts_, true);
  }
}

void DecentralisedAssignment::Round(const DecentralisedParams& params,
                                    const IslandObservation& obs) {
  // Every agent runs the greedy over its own table and follows its own outcome.
  int moves = 0, waits = 0;
  int64_t rewrites = 0;
  for (int a = 0; a < n_; ++a) {
    if (!Consistent(a, params)) {
      ++waits;
      continue;
    }
    Decide(a, params);
    const int before = label_[target_[a]], after = label_[sim_target_[a]];
    float best = 0;
    target_[a] = NearestIn(a, after, obs.cost, &best);
    if (after != before) ++moves, ++switches_[a];
    rewrites += Rewrite(a, obs.cost, counts_, after != before);
  }
  counters_.moves += moves;
  counters_.waits += waits;
  settled_ = moves == 0 && waits == 0 && repicks_since_round_ == 0 && changes_since_round_ == 0 &&
             rewrites == 0;
  moves_last_round_ = moves;
  repicks_since_round_ = 0;
  changes_since_round_ = 0;
}

void DecentralisedAssignment::Broadcast() {
  const std::vector<Entry>& table = tables_[1 - cur_];
  const size_t n = n_;
  // Each agent broadcasts its table (its cluster is what the World reads).
  for (int a = 0; a < n_; ++a) {
    cluster_[a] = label_[target_[a]];
    int64_t known = 0;
    for (size_t k = 0; k < n; ++k) known += table[a * n + k].stamp >= 0;
    ++counters_.messages;
    counters_.entries_sent += known;
    counters_.bytes_sent += kHeaderBytes + known * kEntryBytes;
  }
}

int DecentralisedAssignment::Settle(const DecentralisedParams& params, const IslandObservation& obs,
                                    int max_ticks) {
  int ticks = 0;
  while (ticks < max_ticks) {
    const bool round = tick_ % params.period == 0;
    Step(params, obs);
    ++ticks;
    if (round && settled_) break;
  }
  return ticks;
}

}  // namespace swarm
