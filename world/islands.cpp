#include "world/islands.h"

#include <algorithm>
#include <limits>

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

}  // namespace swarm
