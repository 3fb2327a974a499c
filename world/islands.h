// Island modelling: targets clustered by distance, agents assigned to clusters in balanced
// numbers by a minimum-cost assignment, with hysteresis (the caller keeps the old
// assignment unless the new one is clearly cheaper). Allocation-free after warm-up.
#pragma once

#include <span>
#include <vector>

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

}  // namespace swarm
