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

}  // namespace
}  // namespace swarm
