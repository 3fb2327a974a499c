// Tests for world/islands.h: single-linkage target clusters, balanced quotas and the
// minimum-cost assignment (against brute force over all permutations).
#include "world/islands.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "common/rng.h"

namespace swarm {
namespace {

// Clusters targets on a line at the given x positions.
int ClusterLine(const std::vector<float>& x, float threshold, std::vector<int>* cluster) {
  const int n = static_cast<int>(x.size());
  cluster->assign(n, -7);
  std::vector<int> scratch(n);
  return ClusterTargets(
      n, threshold, [&](int i, int j) { return std::fabs(x[i] - x[j]); }, *cluster, scratch);
}

TEST(ClusterTargetsTest, ChainsMergeAndLabelsFollowFirstAppearance) {
  std::vector<int> cluster;
  // 0, 5, 10 chain (gaps 5 < 6) although 0 and 10 are 10 apart; 30, 34 pair; 100 alone.
  EXPECT_EQ(ClusterLine({0, 5, 10, 30, 34, 100}, 6.0f, &cluster), 3);
  EXPECT_EQ(cluster, (std::vector<int>{0, 0, 0, 1, 1, 2}));
  // Same targets shuffled: labels are numbered by the first target of each cluster.
  // Order 30, 0, 100, 5, 34, 10 -> {30, 34} first (0), {0, 5, 10} next (1), {100} (2).
  EXPECT_EQ(ClusterLine({30, 0, 100, 5, 34, 10}, 6.0f, &cluster), 3);
  EXPECT_EQ(cluster, (std::vector<int>{0, 1, 2, 1, 0, 1}));
  // A chain whose links are found out of order: 10 joins 0 only through 5, listed last.
  EXPECT_EQ(ClusterLine({0, 10, 50, 5}, 6.0f, &cluster), 2);
  EXPECT_EQ(cluster, (std::vector<int>{0, 0, 1, 0}));
}

TEST(ClusterTargetsTest, ThresholdIsStrict) {
  std::vector<int> cluster;
  // Closer than the threshold merges; exactly at it does not.
  EXPECT_EQ(ClusterLine({0, 6}, 6.0f, &cluster), 2);
  EXPECT_EQ(cluster, (std::vector<int>{0, 1}));
  EXPECT_EQ(ClusterLine({0, 5.99f}, 6.0f, &cluster), 1);
  EXPECT_EQ(cluster, (std::vector<int>{0, 0}));
  // A large threshold merges everything; a tiny one separates everything.
  EXPECT_EQ(ClusterLine({0, 20, 40, 60}, 25.0f, &cluster), 1);
  EXPECT_EQ(ClusterLine({0, 20, 40, 60}, 1.0f, &cluster), 4);
  EXPECT_EQ(cluster, (std::vector<int>{0, 1, 2, 3}));
  // Single target.
  EXPECT_EQ(ClusterLine({3}, 1.0f, &cluster), 1);
  EXPECT_EQ(cluster, (std::vector<int>{0}));
}

std::vector<int> Quotas(int agents, const std::vector<int>& cluster_of_target, int clusters) {
  std::vector<int> quota(clusters, -1);
  ClusterQuotas(agents, cluster_of_target, clusters, quota);
  return quota;
}

TEST(ClusterQuotasTest, ProportionalWithLargestRemainder) {
  // 23 agents, cluster sizes 2 and 1 of 3 targets: 46 / 3 = 15 r 1, 23 / 3 = 7 r 2; the
  // one left over goes to the larger remainder, cluster 1.
  EXPECT_EQ(Quotas(23, {0, 0, 1}, 2), (std::vector<int>{15, 8}));
  // Exact: 7 agents over sizes 1, 2, 3, 1 of 7 targets.
  EXPECT_EQ(Quotas(7, {0, 1, 1, 2, 2, 2, 3}, 4), (std::vector<int>{1, 2, 3, 1}));
  // 23 over sizes 7 and 1 of 8: 161 / 8 = 20 r 1, 23 / 8 = 2 r 7 -> {20, 3}.
  EXPECT_EQ(Quotas(23, {0, 0, 0, 0, 0, 0, 0, 1}, 2), (std::vector<int>{20, 3}));
  // Targets listed out of cluster order: cluster 1 has 3 of 4 targets. 10 * 3 / 4 = 7 r 2,
  // 10 / 4 = 2 r 2: tie, lower index first -> {3, 7}.
  EXPECT_EQ(Quotas(10, {1, 0, 1, 1}, 2), (std::vector<int>{3, 7}));
}

TEST(ClusterQuotasTest, TiesGoToLowerIndexAtMostOneEach) {
  // 10 over three equal clusters: 3 each r 1; one left over -> cluster 0.
  EXPECT_EQ(Quotas(10, {0, 1, 2}, 3), (std::vector<int>{4, 3, 3}));
  // 5 over three: 1 each r 2; two left over -> clusters 0 and 1, one each.
  EXPECT_EQ(Quotas(5, {0, 1, 2}, 3), (std::vector<int>{2, 2, 1}));
  // Fewer agents than clusters: 2 over three -> {1, 1, 0}.
  EXPECT_EQ(Quotas(2, {0, 1, 2}, 3), (std::vector<int>{1, 1, 0}));
  // 9 agents, two targets far apart: 4 r 1 each -> {5, 4}.
  EXPECT_EQ(Quotas(9, {0, 1}, 2), (std::vector<int>{5, 4}));
}

TEST(ClusterQuotasTest, InactiveTargetsCountForNoCluster) {
  // Cluster 1's only target is inactive: everyone to cluster 0.
  EXPECT_EQ(Quotas(23, {0, -1}, 2), (std::vector<int>{23, 0}));
  // 23 over sizes 1 and 1 of 2 active targets (the third is off): {12, 11}.
  EXPECT_EQ(Quotas(23, {0, -1, 1}, 2), (std::vector<int>{12, 11}));
  // None active: nobody anywhere.
  EXPECT_EQ(Quotas(5, {-1, -1}, 2), (std::vector<int>{0, 0}));
}

TEST(ClusterQuotasTest, RandomSumsToAgentsAndStaysWithinOneOfShare) {
  Rng rng(4);
  for (int trial = 0; trial < 200; ++trial) {
    const int clusters = 1 + static_cast<int>(rng.Below(6));
    const int targets = clusters + static_cast<int>(rng.Below(10));
    std::vector<int> of(targets);
    for (int t = 0; t < targets; ++t)
      of[t] = t < clusters ? t : static_cast<int>(rng.Below(clusters));
    const int agents = static_cast<int>(rng.Below(40));
    const std::vector<int> q = Quotas(agents, of, clusters);
    EXPECT_EQ(std::accumulate(q.begin(), q.end(), 0), agents);
    for (int c = 0; c < clusters; ++c) {
      const int size = static_cast<int>(std::count(of.begin(), of.end(), c));
      const int floor_share = agents * size / targets;
      EXPECT_GE(q[c], floor_share);
      EXPECT_LE(q[c], floor_share + 1);
    }
  }
}

double BruteForceMinimum(const std::vector<float>& cost, int n) {
  std::vector<int> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    double total = 0;
    for (int r = 0; r < n; ++r) total += cost[r * n + perm[r]];
    best = std::min(best, total);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

double Total(const std::vector<float>& cost, int n, std::span<const int> column) {
  double total = 0;
  for (int r = 0; r < n; ++r) total += cost[r * n + column[r]];
  return total;
}

void ExpectPermutation(std::span<const int> column, int n) {
  ASSERT_EQ(static_cast<int>(column.size()), n);
  std::vector<int> sorted(column.begin(), column.end());
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < n; ++i) EXPECT_EQ(sorted[i], i);
}

TEST(MinCostAssignmentTest, EqualsBruteForceOnRandomMatrices) {
  Rng rng(2718);
  MinCostAssignment solver;  // reused across sizes: buffers kept between calls
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 5 + trial % 3;  // 5, 6, 7
    std::vector<float> cost(n * n);
    for (float& c : cost) {
      // Every third matrix has small integer costs, so that many optima tie.
      c = trial % 3 == 2 ? static_cast<float>(rng.Below(4))
                         : static_cast<float>(rng.Uniform(0, 50));
    }
    const std::span<const int> column = solver.Solve(cost, n);
    ExpectPermutation(column, n);
    EXPECT_NEAR(Total(cost, n, column), BruteForceMinimum(cost, n), 1e-3) << "trial " << trial;
  }
}

TEST(MinCostAssignmentTest, KnownOptima) {
  MinCostAssignment solver;
  // 1 x 1.
  EXPECT_EQ(solver.Solve(std::vector<float>{3.5f}, 1)[0], 0);
  // The anti-diagonal is free, every other entry costs 1: rows map to n - 1 - row.
  const int n = 4;
  std::vector<float> cost(n * n, 1.0f);
  for (int r = 0; r < n; ++r) cost[r * n + (n - 1 - r)] = 0;
  const std::span<const int> column = solver.Solve(cost, n);
  for (int r = 0; r < n; ++r) EXPECT_EQ(column[r], n - 1 - r);
  // Greedy fails here: row 0 is cheapest at column 0 (1), but then row 1 pays 100;
  // the optimum is row 0 -> 1 (2), row 1 -> 0 (3): total 5 < 101.
  const std::span<const int> c2 = solver.Solve(std::vector<float>{1, 2, 3, 100}, 2);
  EXPECT_EQ(c2[0], 1);
  EXPECT_EQ(c2[1], 0);
}

}  // namespace
}  // namespace swarm
