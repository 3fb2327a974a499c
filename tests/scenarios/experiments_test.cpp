// The paper's experiments with the scripted controller: what the swarm must do in each
// hand-built scenario (section V; Figs. 8-12). Five seeds each.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "world/metrics.h"
#include "world/scenario.h"
#include "world/scripted.h"
#include "world/world.h"

namespace swarm {
namespace {

Scenario Load(const std::string& name) {
  return LoadScenario(std::string(SWARM_SOURCE_DIR) + "/scenarios/" + name + ".pbtxt");
}

// Runs one episode with the scripted controller; `each_step` sees the world after every step.
template <class Fn>
EpisodeResult RunEpisode(const Scenario& scenario, uint64_t seed, Fn&& each_step) {
  World world(scenario, seed);
  const int n = world.num_agents();
  std::vector<float> actions(3 * n), obs(static_cast<size_t>(n) * world.obs_size()), rewards(n);
  EpisodeMetrics metrics;
  metrics.Begin(world, 0);
  bool done = false;
  while (!done) {
    ScriptedActions(world, actions);
    done = world.Step(actions, obs, rewards);
    metrics.Record(world);
    each_step(world);
  }
  return metrics.Finish(world);
}

EpisodeResult RunEpisode(const Scenario& scenario, uint64_t seed) {
  return RunEpisode(scenario, seed, [](const World&) {});
}

constexpr uint64_t kSeeds[] = {1, 2, 3, 4, 5};

// Experiment 3 (Figs. 9, 10): with geodesic distance the swarm goes round the wall.
TEST(Experiments, WallGeodesicSurrounds) {
  const Scenario s = Load("exp3_wall");
  for (uint64_t seed : kSeeds)
    EXPECT_GE(RunEpisode(s, seed).surround_fraction, 0.9) << "seed " << seed;
}

// ... and with Euclidean distance it stalls at the wall.
TEST(Experiments, WallEuclideanStalls) {
  Scenario s = Load("exp3_wall");
  s.set_distance(EUCLIDEAN);
  for (uint64_t seed : kSeeds)
    EXPECT_LT(RunEpisode(s, seed).surround_fraction, 0.3) << "seed " << seed;
}

// Experiment 2 (Fig. 8): the one way into the enclosure is found.
TEST(Experiments, EnclosedTargetReached) {
  const Scenario s = Load("exp2_enclosed_target");
  for (uint64_t seed : kSeeds)
    EXPECT_GE(RunEpisode(s, seed).surround_fraction, 0.8) << "seed " << seed;
}

// Experiment 4 (Fig. 11): the swarm passes the hole one drone at a time.
TEST(Experiments, HoleTraversed) {
  const Scenario s = Load("exp4_hole");
  for (uint64_t seed : kSeeds)
    EXPECT_GE(RunEpisode(s, seed).surround_fraction, 0.8) << "seed " << seed;
}

// Experiment 5b (Figs. 12 g-l): two equal sub-swarms while the targets are apart, one swarm
// once they are together again.
TEST(Experiments, SplitAndMerge) {
  const Scenario s = Load("exp5b_split_merge");
  for (uint64_t seed : kSeeds) {
    int apart_steps = 0, checked = 0, split_ok = 0;
    const EpisodeResult r = RunEpisode(s, seed, [&](const World& w) {
      const float gap = Distance(w.target_positions()[0], w.target_positions()[1]);
      apart_steps = gap >= 39 ? apart_steps + 1 : 0;
      // Judge once the targets have been fully apart for 100 steps.
      if (apart_steps < 100) return;
      ++checked;
      int sizes[2] = {0, 0};
      if (w.num_components() == 2) {
        for (int c : w.component()) ++sizes[c];
        if (std::abs(sizes[0] - sizes[1]) <= 1) ++split_ok;
      }
    });
    EXPECT_GT(checked, 100) << "seed " << seed << ": the targets were never apart long";
    EXPECT_EQ(split_ok, checked) << "seed " << seed;
    EXPECT_EQ(r.components_end, 1) << "seed " << seed;
  }
}

// The figures' events (scenarios/fig*.pbtxt), measured through EpisodeResult::events.
std::vector<EpisodeResult> RunSeeds(const std::string& name) {
  const Scenario s = Load(name);
  std::vector<EpisodeResult> runs;
  for (uint64_t seed : kSeeds) runs.push_back(RunEpisode(s, seed));
  return runs;
}

// Fig. 6d: the formed swarm follows the target once it starts to move.
TEST(Figures, FormedSwarmFollowsTheTargetThatStartsToMove) {
  for (const EpisodeResult& r : RunSeeds("fig06d_target_starts_moving")) {
    ASSERT_EQ(r.events.size(), 1u);
    EXPECT_GE(r.events[0].surround, 0.9);
    EXPECT_LT(r.events[0].target_distance, 9);
  }
}

// Fig. 7c-h: the swarm re-surrounds the target relocated behind the box, then tracks it.
TEST(Figures, SwarmReSurroundsTheRelocatedTargetThenTracksIt) {
  for (const EpisodeResult& r : RunSeeds("fig07_target_relocated_then_moves")) {
    ASSERT_EQ(r.events.size(), 2u);
    EXPECT_GE(r.events[0].resurround_steps, 0);
    EXPECT_LE(r.events[0].resurround_steps, 400);
    EXPECT_GE(r.events[1].surround, 0.9);
  }
}

// Fig. 11: the target moves through the hole; the drones follow it one at a time.
TEST(Figures, SwarmFollowsTheTargetThroughTheHole) {
  for (const EpisodeResult& r : RunSeeds("fig11_target_moves_through_the_hole")) {
    ASSERT_EQ(r.events.size(), 1u);
    EXPECT_GE(r.events[0].resurround_steps, 0);
    EXPECT_LE(r.events[0].resurround_steps, 1200);
    EXPECT_GE(r.surround_fraction, 0.8);
  }
}

// Fig. 12 / section III.D: a second target appears, the swarm splits into two sub-swarms;
// it is removed, they merge.
TEST(Figures, SwarmSplitsForAnAddedTargetAndMergesWhenItIsRemoved) {
  for (const EpisodeResult& r : RunSeeds("fig12_target_added_then_removed")) {
    ASSERT_EQ(r.events.size(), 2u);
    EXPECT_EQ(r.events[0].ungrouped_steps, 0);  // two clusters, one component
    EXPECT_GE(r.events[0].regroup_steps, 0);    // two components
    EXPECT_LE(r.events[0].regroup_steps, 300);
    EXPECT_GE(r.events[1].regroup_steps, 0);  // one again
    EXPECT_LE(r.events[1].regroup_steps, 300);
    EXPECT_EQ(r.components_end, 1);
  }
}

// Fig. 13: two targets among obstacles part (split) and come back (merge).
TEST(Figures, SwarmSplitsAndMergesAmongObstacles) {
  for (const EpisodeResult& r : RunSeeds("fig13_targets_among_obstacles")) {
    ASSERT_EQ(r.events.size(), 5u);
    EXPECT_GE(r.events[0].regroup_steps, 0);
    EXPECT_LE(r.events[0].regroup_steps, 400);
    EXPECT_GE(r.events[2].regroup_steps, 0);
    EXPECT_LE(r.events[2].regroup_steps, 500);
    EXPECT_EQ(r.components_end, 1);
  }
}

// Fig. 15: the target outruns the drones (10 units/s against 6), yet the swarm follows it:
// its mean distance to the target stays within 2 D_c.
TEST(Figures, SwarmFollowsTheFastTarget) {
  for (const EpisodeResult& r : RunSeeds("fig15_fast_target")) {
    EXPECT_LT(r.mean_target_distance, 18);
    EXPECT_LT(r.surround_fraction, 0.8);  // and does not keep up with it
  }
}

}  // namespace
}  // namespace swarm
