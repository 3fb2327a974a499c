// Tests for world/islands.h: single-linkage target clusters, balanced quotas, the
// minimum-cost assignment (against brute force over all permutations) and the decentralised
// assignment (against the minimum-cost one, on hand-made swarms).
#include "world/islands.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/rng.h"

namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace

// Not inlined: GCC would otherwise see free() of a pointer from operator new (and warn).
[[gnu::noinline]] void* operator new(std::size_t size) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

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

// A swarm at hand-made positions: Euclidean costs, targets clustered over the active ones.
struct Swarm {
  std::vector<Vec3f> agents, targets;
  std::vector<uint8_t> active;
  float cluster_distance = 18;
  std::vector<float> cost;
  std::vector<int> cluster, scratch;
  int clusters = 0;

  int n() const { return static_cast<int>(agents.size()); }
  int t() const { return static_cast<int>(targets.size()); }
  // Costs and clusters after positions or `active` changed.
  void Update() {
    if (active.empty()) active.assign(t(), 1);
    cost.resize(static_cast<size_t>(n()) * t());
    for (int a = 0; a < n(); ++a)
      for (int j = 0; j < t(); ++j) cost[a * t() + j] = Distance(agents[a], targets[j]);
    cluster.assign(t(), -1);
    scratch.assign(t(), 0);
    const float inf = std::numeric_limits<float>::infinity();
    clusters = ClusterTargets(
        t(), cluster_distance,
        [&](int i, int j) {
          return active[i] && active[j] ? Distance(targets[i], targets[j]) : inf;
        },
        cluster, scratch);
  }
  IslandObservation Observation() const { return {cost, cluster, clusters, active, agents}; }
  // Cost of agent a to its nearest active target of cluster c.
  double ClusterCost(int a, int c) const {
    double best = std::numeric_limits<double>::infinity();
    for (int j = 0; j < t(); ++j)
      if (active[j] && cluster[j] == c) best = std::min<double>(best, cost[a * t() + j]);
    return best;
  }
  std::vector<int> Quotas() const {
    std::vector<int> labels(t()), quota(clusters);
    for (int j = 0; j < t(); ++j) labels[j] = active[j] ? cluster[j] : -1;
    ClusterQuotas(n(), labels, clusters, quota);
    return quota;
  }
  // The central optimum over the same quotas, as World::AssignIslands builds it.
  double Optimum() const {
    const std::vector<int> quota = Quotas();
    std::vector<int> slot_cluster;
    for (int c = 0; c < clusters; ++c) slot_cluster.insert(slot_cluster.end(), quota[c], c);
    std::vector<float> m(static_cast<size_t>(n()) * n());
    for (int a = 0; a < n(); ++a)
      for (int s = 0; s < n(); ++s) m[a * n() + s] = ClusterCost(a, slot_cluster[s]);
    MinCostAssignment solver;
    return Total(m, n(), solver.Solve(m, n()));
  }
};

// `count` agents 2 apart in rows of five from `origin`: one connected group for D_c = 9.
std::vector<Vec3f> Grid(int count, Vec3f origin) {
  std::vector<Vec3f> p(count);
  for (int i = 0; i < count; ++i) p[i] = origin + Vec3f{2.0f * (i % 5), 2.0f * (i / 5), 0};
  return p;
}

double TotalCost(const Swarm& s, const DecentralisedAssignment& d) {
  double total = 0;
  for (int a = 0; a < s.n(); ++a) total += s.ClusterCost(a, d.agent_cluster()[a]);
  return total;
}

std::vector<int> Counts(const Swarm& s, const DecentralisedAssignment& d) {
  std::vector<int> counts(s.clusters, 0);
  for (int a = 0; a < s.n(); ++a) {
    EXPECT_EQ(d.agent_cluster()[a], s.cluster[d.agent_target()[a]]) << "agent " << a;
    EXPECT_TRUE(s.active[d.agent_target()[a]]) << "agent " << a;
    ++counts[d.agent_cluster()[a]];
  }
  return counts;
}

// Steps `rounds` periods; returns the last round (0-based) in which an agent moved, -1 if none.
int RunRounds(DecentralisedAssignment* d, const DecentralisedParams& params, const Swarm& s,
              int rounds) {
  EXPECT_EQ(d->tick() % params.period, 0);
  int last = -1;
  for (int r = 0; r < rounds; ++r) {
    d->Step(params, s.Observation());  // the round's tick
    if (d->moves_last_round() > 0) last = r;
    for (int i = 1; i < params.period; ++i) d->Step(params, s.Observation());
  }
  return last;
}

int Sum(std::span<const int> v) { return std::accumulate(v.begin(), v.end(), 0); }

TEST(DecentralisedAssignmentTest, OneGroupTwoFarClustersReachesQuotasAtTheOptimum) {
  // 23 agents, x in {-5, -3, -1, 1, 3}: 15 nearer target 0, 8 nearer target 1, 200 apart.
  Swarm s;
  s.agents = Grid(23, {-5, 0, 0});
  s.targets = {{-100, 4, 0}, {100, 4, 0}};
  s.Update();
  ASSERT_EQ(s.clusters, 2);
  ASSERT_EQ(s.Quotas(), (std::vector<int>{12, 11}));
  const DecentralisedParams params;
  DecentralisedAssignment d;
  d.Reset(s.n(), s.t());
  // Round 0 everyone takes its nearest cluster, knowing only itself; by round 1 (tick 10)
  // every table is full and the 3 of cluster 0's excess with the smallest regret move.
  const int last = RunRounds(&d, params, s, 30);
  EXPECT_EQ(last, 1);
  EXPECT_EQ(Counts(s, d), (std::vector<int>{12, 11}));
  EXPECT_EQ(Sum(d.switches()), 3);
  EXPECT_NEAR(TotalCost(s, d), s.Optimum(), 1e-3);
  // Each agent is in its cheaper cluster where the quotas allow: whoever is in cluster 1
  // gives up less (cost to 1 minus cost to 0) than anyone in cluster 0.
  double worst_in_1 = -1e9, best_in_0 = 1e9;
  for (int a = 0; a < s.n(); ++a) {
    const double regret = s.ClusterCost(a, 1) - s.ClusterCost(a, 0);
    if (d.agent_cluster()[a] == 1) {
      worst_in_1 = std::max(worst_in_1, regret);
    } else {
      best_in_0 = std::min(best_in_0, regret);
    }
  }
  EXPECT_LE(worst_in_1, best_in_0);
  EXPECT_TRUE(d.settled());
  // Settle from scratch reaches the same assignment.
  DecentralisedAssignment e;
  e.Reset(s.n(), s.t());
  const int ticks = e.Settle(params, s.Observation(), 1000);
  EXPECT_LE(ticks, 31);
  EXPECT_TRUE(e.settled());
  EXPECT_TRUE(
      std::equal(d.agent_target().begin(), d.agent_target().end(), e.agent_target().begin()));
}

TEST(DecentralisedAssignmentTest, WithinTenPercentOfTheMinCostAssignment) {
  Rng rng(515);
  const DecentralisedParams params;
  DecentralisedAssignment d;
  double worst = 0, sum = 0;
  int max_ticks = 0, instances = 0;
  auto random_in = [&](float lo, float hi) {
    return Vec3f{static_cast<float>(rng.Uniform(lo, hi)), static_cast<float>(rng.Uniform(lo, hi)),
                 static_cast<float>(rng.Uniform(lo, hi))};
  };
  for (int trial = 0; trial < 12; ++trial) {
    Swarm s;
    s.targets.resize(2 + trial % 4);
    for (Vec3f& t : s.targets) t = random_in(0, 60);
    // A compact swarm, everyone in range of everyone (D_c = 9 covers a 5-wide cube).
    s.agents.resize(23);
    for (Vec3f& a : s.agents) a = random_in(27, 32);
    s.Update();
    d.Reset(s.n(), s.t());
    // Settle where it is, then the targets move far: a balanced but costly start.
    for (int phase = 0; phase < 2; ++phase) {
      if (phase == 1) {
        for (Vec3f& t : s.targets) t = random_in(0, 60);
        s.Update();
      }
      const int ticks = d.Settle(params, s.Observation(), 2000);
      EXPECT_TRUE(d.settled()) << "trial " << trial << " phase " << phase;
      const std::vector<int> counts = Counts(s, d);
      EXPECT_EQ(counts, s.Quotas()) << "trial " << trial << " phase " << phase;
      const double ratio = TotalCost(s, d) / s.Optimum();
      EXPECT_LE(ratio, 1.10) << "trial " << trial << " phase " << phase;
      worst = std::max(worst, ratio);
      sum += ratio;
      max_ticks = std::max(max_ticks, ticks);
      ++instances;
    }
  }
  RecordProperty("worst_cost_over_optimum", std::to_string(worst));
  RecordProperty("mean_cost_over_optimum", std::to_string(sum / instances));
  RecordProperty("max_ticks_to_settle", max_ticks);
}

// Two groups 100 apart (never in range of each other), each near its own target.
Swarm TwoGroups(int near_0, int near_1) {
  Swarm s;
  s.agents = Grid(near_0, {-54, 0, 0});
  const std::vector<Vec3f> far = Grid(near_1, {46, 0, 0});
  s.agents.insert(s.agents.end(), far.begin(), far.end());
  s.targets = {{-60, 2, 0}, {60, 2, 0}};
  s.Update();
  return s;
}

TEST(DecentralisedAssignmentTest, DisconnectedGroupsKeepTheirClusters) {
  const DecentralisedParams params;
  DecentralisedAssignment d;
  {
    // 12 and 11, the quotas: nobody ever moves in 200 rounds.
    const Swarm s = TwoGroups(12, 11);
    d.Reset(s.n(), s.t());
    EXPECT_EQ(RunRounds(&d, params, s, 200), -1);
    EXPECT_EQ(Counts(s, d), (std::vector<int>{12, 11}));
    for (int a = 0; a < s.n(); ++a) EXPECT_EQ(d.agent_cluster()[a], a < 12 ? 0 : 1);
    EXPECT_EQ(Sum(d.switches()), 0);
    // Each table holds only its own group.
    for (int a = 0; a < s.n(); ++a)
      for (int b = 0; b < s.n(); ++b) EXPECT_EQ(d.table(a)[b].stamp >= 0, (a < 12) == (b < 12));
  }
  {
    // 15 near target 0: that group sees cluster 0 three over its quota of 12 and sends its
    // three cheapest to cluster 1, once; the other group sees 8 of 11 and stays.
    const Swarm s = TwoGroups(15, 8);
    d.Reset(s.n(), s.t());
    EXPECT_EQ(RunRounds(&d, params, s, 200), 1);
    EXPECT_EQ(Counts(s, d), (std::vector<int>{12, 11}));
    EXPECT_EQ(Sum(d.switches()), 3);
    for (int a = 15; a < s.n(); ++a) EXPECT_EQ(d.agent_cluster()[a], 1);
    // The three of the first group with the smallest regret (x = -46, nearest target 1).
    for (int a = 0; a < 15; ++a)
      EXPECT_EQ(d.agent_cluster()[a], s.agents[a].x == -46.0f ? 1 : 0) << "agent " << a;
  }
}

TEST(DecentralisedAssignmentTest, GroupsThatMetBeforeKeepTheQuotasAfterTheySplit) {
  // Together between the targets for 5 rounds (12/11), then agents 0..14 go near target 0
  // and 15..22 near target 1, out of range of each other. Each group keeps counting the
  // other where it last heard of it, and plans no move for agents it cannot reach (a swap
  // with one would look cheap: their costs are from before the split). So nobody moves:
  // whoever is far from its cluster flies there (in the World) and is heard again.
  const DecentralisedParams params;
  Swarm s;
  s.agents = Grid(23, {-4, 0, 0});
  s.targets = {{-60, 2, 0}, {60, 2, 0}};
  s.Update();
  DecentralisedAssignment d;
  d.Reset(s.n(), s.t());
  RunRounds(&d, params, s, 5);
  ASSERT_EQ(Counts(s, d), (std::vector<int>{12, 11}));
  const int switches = Sum(d.switches());
  const std::vector<int> before(d.agent_cluster().begin(), d.agent_cluster().end());
  for (int a = 0; a < s.n(); ++a) s.agents[a].x += a < 15 ? -50.0f : 50.0f;
  s.Update();
  EXPECT_EQ(RunRounds(&d, params, s, 200), -1);
  EXPECT_EQ(Sum(d.switches()), switches);
  EXPECT_TRUE(std::equal(before.begin(), before.end(), d.agent_cluster().begin()));
  EXPECT_EQ(Counts(s, d), (std::vector<int>{12, 11}));
  EXPECT_TRUE(d.settled());
}

// Agents that cannot hear each other act only for their share: a lone agent of an
// over-quota cluster holds 1/10 of its excess of 5, rounded down to nothing, so scattered
// agents do not all leave at once (each would otherwise see the excess and take it on
// itself); once they meet, the group sheds exactly the excess.
TEST(DecentralisedAssignmentTest, ScatteredAgentsWaitUntilTheyMeet) {
  const DecentralisedParams params;
  Swarm s;
  s.agents = Grid(10, {-4, 0, 0});
  s.targets = {{0, -40, 0}, {0, 40, 0}};
  s.active = {1, 0};
  s.Update();
  DecentralisedAssignment d;
  d.Reset(s.n(), s.t());
  RunRounds(&d, params, s, 3);
  ASSERT_EQ(Counts(s, d), (std::vector<int>{10, 0}));
  const std::vector<Vec3f> together = s.agents;
  for (int a = 0; a < s.n(); ++a) s.agents[a] = {100.0f * a, 0, 0};  // out of range of all
  s.active = {1, 1};
  s.Update();
  EXPECT_EQ(RunRounds(&d, params, s, 50), -1);
  EXPECT_EQ(Counts(s, d), (std::vector<int>{10, 0}));
  s.agents = together;
  s.Update();
  RunRounds(&d, params, s, 10);
  EXPECT_EQ(Counts(s, d), (std::vector<int>{5, 5}));
  EXPECT_EQ(Sum(d.switches()), 5);
}

TEST(DecentralisedAssignmentTest, SwapsFollowTargetsThatTradePlaces) {
  // Settled at the optimum, then the two targets trade places: every agent is now in the
  // costlier cluster, both at quota, so nobody has room; only swaps restore the optimum.
  // Pairs whose swap would save less than 20% of their cost (those near x = 0) stay.
  const DecentralisedParams params;
  Swarm s;
  for (int i = 0; i < 23; ++i) s.agents.push_back({-22.0f + 2 * i, 0, 0});
  s.targets = {{-40, 0, 0}, {40, 0, 0}};
  s.Update();
  DecentralisedAssignment d;
  d.Reset(s.n(), s.t());
  RunRounds(&d, params, s, 3);
  ASSERT_NEAR(TotalCost(s, d), s.Optimum(), 1e-3);
  std::swap(s.targets[0], s.targets[1]);
  s.Update();
  const double crossed = TotalCost(s, d);
  EXPECT_GT(crossed, 1.5 * s.Optimum());
  EXPECT_LE(RunRounds(&d, params, s, 50), 2);
  EXPECT_EQ(Counts(s, d), (std::vector<int>{12, 11}));
  EXPECT_LE(TotalCost(s, d), 1.05 * s.Optimum());
  EXPECT_LE(*std::max_element(d.switches().begin(), d.switches().end()), 1);
  RecordProperty("traded_places_cost_over_optimum", std::to_string(TotalCost(s, d) / s.Optimum()));
}

TEST(DecentralisedAssignmentTest, RemovedTargetItsAgentsRepickAndTheSwarmMerges) {
  const DecentralisedParams params;
  Swarm s;
  s.agents = Grid(23, {-5, 0, 0});
  s.targets = {{-100, 4, 0}, {100, 4, 0}};
  s.Update();
  DecentralisedAssignment d;
  d.Reset(s.n(), s.t());
  RunRounds(&d, params, s, 5);
  ASSERT_EQ(Counts(s, d), (std::vector<int>{12, 11}));
  // Target 1 removed: its 11 agents re-pick at once, at a tick that is not a round.
  d.Step(params, s.Observation());
  s.active[1] = 0;
  s.Update();
  ASSERT_EQ(s.Quotas(), (std::vector<int>{23, 0}));
  d.Step(params, s.Observation());
  EXPECT_EQ(d.counters().repicks, 11);
  for (int a = 0; a < s.n(); ++a) EXPECT_EQ(d.agent_target()[a], 0) << "agent " << a;
  const int switches = Sum(d.switches());
  for (int i = 2; i < params.period; ++i) d.Step(params, s.Observation());
  EXPECT_EQ(RunRounds(&d, params, s, 100), -1);
  EXPECT_EQ(Sum(d.switches()), switches);
  EXPECT_EQ(Counts(s, d), (std::vector<int>{23, 0}));
  // Back again: the swarm splits to the quotas within two rounds and stays.
  s.active[1] = 1;
  s.Update();
  EXPECT_LE(RunRounds(&d, params, s, 100), 1);
  EXPECT_EQ(Counts(s, d), (std::vector<int>{12, 11}));
  EXPECT_NEAR(TotalCost(s, d), s.Optimum(), 1e-3);
  // Every target gone: nothing changes.
  s.active = {0, 0};
  s.Update();
  const std::vector<int> targets(d.agent_target().begin(), d.agent_target().end());
  RunRounds(&d, params, s, 3);
  EXPECT_TRUE(std::equal(targets.begin(), targets.end(), d.agent_target().begin()));
}

TEST(DecentralisedAssignmentTest, EquallyNearClustersDoNotOscillate) {
  const DecentralisedParams params;
  DecentralisedAssignment d;
  for (const float jitter : {0.0f, 0.3f}) {
    // On the plane x = 0 both targets are exactly as far; with jitter, alternately a little
    // nearer one or the other.
    Swarm s;
    s.agents.resize(23);
    for (int i = 0; i < 23; ++i)
      s.agents[i] = {(i % 2 == 0 ? jitter : -jitter), 2.0f * (i % 5), 2.0f * (i / 5)};
    s.targets = {{-50, 4, 4}, {50, 4, 4}};
    s.Update();
    d.Reset(s.n(), s.t());
    EXPECT_LE(RunRounds(&d, params, s, 200), 1) << "jitter " << jitter;
    EXPECT_EQ(Counts(s, d), (std::vector<int>{12, 11}));
    EXPECT_LE(*std::max_element(d.switches().begin(), d.switches().end()), 1);
    if (jitter == 0) {
      // Exact ties: all take target 0 (lower id), agents 0..10 (lower ids) move to 1.
      for (int a = 0; a < 23; ++a) EXPECT_EQ(d.agent_cluster()[a], a < 11 ? 1 : 0);
    }
  }
}

// Agents in a line about 8 apart (D_c = 9): 22 or 39 hops end to end, more than a period,
// so news of a move reaches the far end only rounds later. Agents sit rounds out until their
// table is a consistent snapshot; acting on disagreeing tables, some would overshoot and
// move back. Each agent moves at most once.
TEST(DecentralisedAssignmentTest, ChainLongerThanThePeriodMovesEachAgentAtMostOnce) {
  for (const int agents : {23, 40}) {
    for (const int period : {3, 10}) {
      for (const int targets : {2, 3}) {
        Rng rng(agents * 7 + 1);
        SCOPED_TRACE(std::to_string(agents) + " agents, period " + std::to_string(period) +
                     ", targets " + std::to_string(targets));
        DecentralisedParams params;
        params.period = period;
        Swarm s;
        // 23 in a straight line 8 apart; 40 jittered sideways, 7 apart.
        for (int i = 0; i < agents; ++i)
          s.agents.push_back(agents == 23
                                 ? Vec3f{0, 8.0f * i, 0}
                                 : Vec3f{static_cast<float>(rng.Uniform(-3, 3)), 7.0f * i, 0});
        s.targets = {{-300, 4.0f * agents, 0}, {310, 4.0f * agents, 0}, {0, -200, 0}};
        s.targets.resize(targets);
        s.Update();
        DecentralisedAssignment d;
        d.Reset(s.n(), s.t());
        const int last = RunRounds(&d, params, s, 2400 / period);
        EXPECT_LE(last * period, 250);
        EXPECT_EQ(Counts(s, d), s.Quotas());
        EXPECT_EQ(*std::max_element(d.switches().begin(), d.switches().end()), 1);
        EXPECT_GT(d.counters().waits, 0);
        EXPECT_TRUE(d.settled());
        EXPECT_LE(TotalCost(s, d) / s.Optimum(), 1.01);
        if (agents == 23 && period == 10 && targets == 2) {
          // All start in cluster 0 (nearer): exactly its excess of 11 moves.
          EXPECT_EQ(Sum(d.switches()), 11);
          RecordProperty("chain_last_move_round", last);
        }
      }
    }
  }
}

TEST(DecentralisedAssignmentTest, MessageCountersOnALineOfThree) {
  // 0 - 1 - 2, 8 apart: 0 and 2 hear only 1. Known entries per table: ticks 0, 1, 2 ->
  // {1, 1, 1}, {2, 3, 2}, {3, 3, 3}.
  const DecentralisedParams params;
  Swarm s;
  s.agents = {{0, 0, 0}, {8, 0, 0}, {16, 0, 0}};
  s.targets = {{8, 40, 0}};
  s.Update();
  DecentralisedAssignment d;
  d.Reset(s.n(), s.t());
  for (int i = 0; i < 3; ++i) d.Step(params, s.Observation());
  const DecentralisedAssignment::Counters& c = d.counters();
  EXPECT_EQ(c.ticks, 3);
  EXPECT_EQ(c.agent_ticks, 9);
  EXPECT_EQ(c.messages, 9);
  EXPECT_EQ(c.entries_sent, 3 + 7 + 9);
  EXPECT_EQ(c.bytes_sent, 9 * 4 + 19 * 28);
  EXPECT_EQ(c.receptions, 3 * 4);  // ordered pairs in range, every tick
  // What was heard at tick t is what was sent at t - 1: 0, then 4 x 1, then 3 + 2 + 2 + 3.
  EXPECT_EQ(c.entries_received, 0 + 4 + 10);
  EXPECT_EQ(c.moves, 0);
  EXPECT_EQ(c.repicks, 0);
  EXPECT_DOUBLE_EQ(c.MessagesPerAgentTick(), 1.0);
  EXPECT_DOUBLE_EQ(c.EntriesPerAgentTick(), 19.0 / 9);
  EXPECT_DOUBLE_EQ(c.BytesPerMessage(), (9 * 4 + 19 * 28) / 9.0);
  EXPECT_EQ(sizeof(DecentralisedAssignment::Entry), 28u);
}

TEST(DecentralisedAssignmentTest, MessageVolumeOfOneGroupIsTheFullTable) {
  // Once every table is full, each agent sends N = 23 entries per tick: 4 + 23 x 28 bytes.
  const DecentralisedParams params;
  Swarm s;
  s.agents = Grid(23, {-5, 0, 0});
  s.targets = {{-100, 4, 0}, {100, 4, 0}};
  s.Update();
  DecentralisedAssignment d;
  d.Reset(s.n(), s.t());
  RunRounds(&d, params, s, 2);
  const DecentralisedAssignment::Counters warm = d.counters();
  RunRounds(&d, params, s, 10);
  const DecentralisedAssignment::Counters& c = d.counters();
  const int64_t agent_ticks = c.agent_ticks - warm.agent_ticks;
  EXPECT_EQ(agent_ticks, 23 * 100);
  EXPECT_EQ(c.messages - warm.messages, agent_ticks);
  EXPECT_EQ(c.entries_sent - warm.entries_sent, 23 * agent_ticks);
  EXPECT_EQ(c.bytes_sent - warm.bytes_sent, (4 + 23 * 28) * agent_ticks);
  RecordProperty("entries_per_agent_tick", std::to_string(c.EntriesPerAgentTick()));
  RecordProperty("bytes_per_message", std::to_string(c.BytesPerMessage()));
}

TEST(DecentralisedAssignmentTest, FollowsTargetsThatSplitAndMergeLikeExp5b) {
  // Exp. 5b in miniature: two targets 6 apart move 40 apart, wait and come back, while each
  // agent flies towards its own target (0.08 of the way per tick, stopping 4 short, with a
  // little noise). Apart, the swarm splits 12/11; together again, it is one cluster.
  const DecentralisedParams params;
  Rng rng(5);
  Swarm s;
  s.agents.resize(23);
  auto uniform = [&](float lo, float hi) { return static_cast<float>(rng.Uniform(lo, hi)); };
  for (Vec3f& a : s.agents) a = {uniform(25, 35), uniform(25, 35), uniform(25, 35)};
  s.targets = {{30, 27, 30}, {30, 33, 30}};
  DecentralisedAssignment d;
  d.Reset(s.n(), s.t());
  for (int tick = 0; tick < 1400; ++tick) {
    const float apart = tick < 250   ? 0
                        : tick < 462 ? (tick - 250) * 17.0f / 212
                        : tick < 712 ? 17
                        : tick < 924 ? 17 - (tick - 712) * 17.0f / 212
                                     : 0;
    s.targets[0].y = 27 - apart;
    s.targets[1].y = 33 + apart;
    s.Update();
    d.Step(params, s.Observation());
    if (tick == 700) {
      ASSERT_EQ(s.clusters, 2);
      EXPECT_EQ(Counts(s, d), (std::vector<int>{12, 11}));
    }
    for (int a = 0; a < s.n(); ++a) {
      const Vec3f to = s.targets[d.agent_target()[a]] - s.agents[a];
      const float len = Norm(to);
      if (len > 4) s.agents[a] += to * (0.08f * std::min(len, 10.0f) / len);
      s.agents[a] += Vec3f{uniform(-0.1f, 0.1f), uniform(-0.1f, 0.1f), uniform(-0.1f, 0.1f)};
    }
  }
  EXPECT_EQ(s.clusters, 1);
  EXPECT_EQ(Counts(s, d), (std::vector<int>{23}));
  // Only the split needed moves: one agent each at most, as many as the quotas required.
  EXPECT_LE(*std::max_element(d.switches().begin(), d.switches().end()), 1);
  EXPECT_GT(d.counters().moves, 0);
  RecordProperty("exp5b_moves", static_cast<int>(d.counters().moves));
}

// A run with every code path: a chain, moving targets, a removal and a re-addition.
std::vector<int> Trajectory(DecentralisedAssignment* d) {
  const DecentralisedParams params;
  Swarm s;
  Rng rng(99);
  for (int i = 0; i < 23; ++i)
    s.agents.push_back({static_cast<float>(rng.Uniform(0, 40)), 4.0f * i, 0});
  s.targets = {{-50, 40, 0}, {90, 40, 0}, {20, -60, 0}};
  s.Update();
  d->Reset(s.n(), s.t());
  std::vector<int> out;
  for (int tick = 0; tick < 600; ++tick) {
    if (tick == 200) s.active[2] = 0;
    if (tick == 400) s.active[2] = 1;
    for (Vec3f& t : s.targets) t.y += 0.1f;
    s.Update();
    d->Step(params, s.Observation());
    out.insert(out.end(), d->agent_target().begin(), d->agent_target().end());
  }
  for (int a = 0; a < s.n(); ++a)
    for (const DecentralisedAssignment::Entry& e : d->table(a))
      out.insert(out.end(), {e.stamp, e.target, e.room_target, e.pref_target,
                             static_cast<int>(e.cost * 1000)});
  out.push_back(static_cast<int>(d->counters().moves));
  return out;
}

TEST(DecentralisedAssignmentTest, SameInputsSameOutputs) {
  DecentralisedAssignment d, e;
  const std::vector<int> first = Trajectory(&d);
  EXPECT_EQ(first, Trajectory(&e));
  EXPECT_EQ(first, Trajectory(&d));  // and after a Reset
  EXPECT_GT(d.counters().moves, 0);
  EXPECT_GT(d.counters().repicks, 0);
}

TEST(DecentralisedAssignmentTest, StepDoesNotAllocateAfterReset) {
  const DecentralisedParams params;
  Swarm s;
  for (int i = 0; i < 23; ++i) s.agents.push_back({0, 8.0f * i, 0});
  s.targets = {{-300, 88, 0}, {310, 88, 0}, {0, 500, 0}};
  s.Update();
  DecentralisedAssignment d;
  d.Reset(s.n(), s.t());
  const IslandObservation obs = s.Observation();
  allocations = 0;
  counting = true;
  for (int i = 0; i < 300; ++i) d.Step(params, obs);
  d.Settle(params, obs, 300);
  counting = false;
  EXPECT_EQ(allocations.load(), 0);
  EXPECT_GT(d.counters().moves, 0);
}

TEST(DecentralisedAssignmentTest, ResetRejectsSizesOutOfRange) {
  DecentralisedAssignment d;
  EXPECT_THROW(d.Reset(0, 2), std::invalid_argument);
  EXPECT_THROW(d.Reset(5, 0), std::invalid_argument);
  EXPECT_THROW(d.Reset(40000, 2), std::invalid_argument);
}

}  // namespace
}  // namespace swarm
