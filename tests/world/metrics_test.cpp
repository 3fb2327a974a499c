// Tests for world/metrics.h: the per-episode fields on hand-built worlds, against values
// computed here from the agents' placements and the world's own state.
#include "world/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "world/scenario.h"

namespace swarm {
namespace {

void Set(Vec3* v, Vec3f p) { v->set_x(p.x), v->set_y(p.y), v->set_z(p.z); }

// `agents` drones, no obstacles, no ToF, fixed targets at `targets`.
Scenario Hand(int agents, float arena, const std::vector<Vec3f>& targets) {
  Scenario s;
  s.set_name("hand");
  s.set_arena_size(arena);
  s.set_voxel_size(1);
  s.mutable_agents()->set_count(agents);
  s.mutable_sensing()->set_tof_sensors(0);
  s.mutable_targets()->set_count(static_cast<int>(targets.size()));
  for (const Vec3f& t : targets) Set(s.mutable_targets()->add_placed()->mutable_position(), t);
  ValidateScenario(s, nullptr);
  return s;
}

void Place(World* w, const std::vector<Vec3f>& at) {
  for (int a = 0; a < static_cast<int>(at.size()); ++a) w->SetAgentPosition(a, at[a]);
  w->Sense();
}

// Steps `steps` times with one constant action for every agent, recording each step.
void Fly(World* w, EpisodeMetrics* m, int steps, Vec3f action = {0, 0, 0}) {
  const int n = w->num_agents();
  std::vector<float> actions, obs(static_cast<size_t>(n) * w->obs_size()), rewards(n);
  for (int a = 0; a < n; ++a) actions.insert(actions.end(), {action.x, action.y, action.z});
  for (int i = 0; i < steps; ++i) {
    w->Step(actions, obs, rewards);
    m->Record(*w);
  }
}

// Four drones 4, 6, 5 and 8 from the target, held still: speed 0, distance 5.75, one
// component (each within D_c = 9 of another) for one cluster, no collisions.
TEST(EpisodeMetricsTest, HeldStillAgentsHaveSpeedZeroAndTheirPlacedDistances) {
  World w(Hand(4, 40, {{20, 20, 20}}), 1);
  Place(&w, {{24, 20, 20}, {20, 26, 20}, {20, 20, 15}, {20, 20, 28}});
  EpisodeMetrics m;
  m.Begin(w, 0);
  Fly(&w, &m, 20);
  const EpisodeResult r = m.Finish(w);
  EXPECT_EQ(r.agents, 4);
  EXPECT_EQ(r.steps, 20);
  EXPECT_NEAR(r.mean_speed, 0, 1e-6);
  EXPECT_NEAR(r.mean_target_distance, (4 + 6 + 5 + 8) / 4.0, 1e-4);
  EXPECT_DOUBLE_EQ(r.components_last100, 1);
  EXPECT_DOUBLE_EQ(r.clusters_last100, 1);
  EXPECT_DOUBLE_EQ(r.components_match_fraction, 1);
  EXPECT_EQ(r.obstacle_collisions + r.agent_collisions, 0);
  EXPECT_DOUBLE_EQ(r.obstacle_collisions_per_agent, 0);
  EXPECT_DOUBLE_EQ(r.agent_collisions_per_agent, 0);
  const std::string json = r.ToJson();
  for (const char* key : {"\"mean_speed\": 0", "\"components_match_fraction\": 1", "\"agents\": 4",
                          "\"mean_target_distance\": 5.75", "\"surround_fraction\": "})
    EXPECT_NE(json.find(key), std::string::npos) << key << " in " << json;
}

// Flying: the means over agents and steps of |v| and of the distance to the assigned target,
// as this test sums them from the world after every step.
TEST(EpisodeMetricsTest, MeanSpeedAndDistanceAreMeansOverAgentsAndSteps) {
  World w(Hand(5, 40, {{30, 20, 20}}), 1);
  Place(&w, {{5, 10, 20}, {5, 14, 20}, {5, 18, 20}, {5, 22, 20}, {5, 26, 20}});
  EpisodeMetrics m;
  m.Begin(w, 0);
  const int n = w.num_agents(), steps = 60;
  std::vector<float> actions, obs(static_cast<size_t>(n) * w.obs_size()), rewards(n);
  for (int a = 0; a < n; ++a) actions.insert(actions.end(), {0.5f, 0.1f * a, 0});
  double speed = 0, distance = 0;
  for (int i = 0; i < steps; ++i) {
    w.Step(actions, obs, rewards);
    m.Record(w);
    for (int a = 0; a < n; ++a) {
      speed += Norm(w.agent_velocities()[a]) / (n * steps);
      distance += Distance(w.agent_positions()[a], w.target_positions()[0]) / (n * steps);
    }
  }
  const EpisodeResult r = m.Finish(w);
  EXPECT_GT(r.mean_speed, 1.0);  // the commanded 3 to 3.4 units/s after a quarter second
  EXPECT_LT(r.mean_speed, 0.6 * w.scenario().agents().max_speed());
  EXPECT_NEAR(r.mean_speed, speed, 1e-6 * speed);
  EXPECT_NEAR(r.mean_target_distance, distance, 1e-6 * distance);
}

// Two targets 40 apart are two clusters. 60 steps with all nine drones bunched at the first
// (one component), then 90 with five at the first and four at the second (two): over the
// last 100 steps 1.9 components for 2 clusters, equal at 90 of the 150 steps.
TEST(EpisodeMetricsTest, ComponentsAgainstClustersOverTheLast100Steps) {
  World w(Hand(9, 50, {{5, 25, 25}, {45, 25, 25}}), 1);
  std::vector<Vec3f> bunched, split;
  for (int a = 0; a < 9; ++a) {
    bunched.push_back({8 + 2.0f * (a % 3), 22 + 2.0f * (a / 3), 25});
    split.push_back({(a < 5 ? 8.0f : 42.0f) + 2.0f * (a % 2), 22 + 2.0f * (a % 3), 25});
  }
  Place(&w, bunched);
  ASSERT_EQ(w.num_clusters(), 2);
  EpisodeMetrics m;
  m.Begin(w, 0);
  Fly(&w, &m, 60);
  EXPECT_EQ(w.num_components(), 1);
  Place(&w, split);
  Fly(&w, &m, 90);
  EXPECT_EQ(w.num_components(), 2);
  const EpisodeResult r = m.Finish(w);
  EXPECT_NEAR(r.components_last100, 1.9, 1e-12);
  EXPECT_DOUBLE_EQ(r.clusters_last100, 2);
  EXPECT_NEAR(r.components_match_fraction, 90.0 / 150, 1e-12);
}

// Two drones placed touching: each starts one agent collision; per agent = count / agents.
TEST(EpisodeMetricsTest, CollisionsPerAgentAreCountsOverAgents) {
  World w(Hand(4, 40, {{20, 20, 20}}), 1);
  Place(&w, {{24, 20, 20}, {24.8f, 20, 20}, {20, 20, 15}, {20, 25, 25}});
  EpisodeMetrics m;
  m.Begin(w, 0);
  Fly(&w, &m, 10);
  const EpisodeResult r = m.Finish(w);
  EXPECT_GE(r.agent_collisions, 2);
  EXPECT_DOUBLE_EQ(r.agent_collisions_per_agent, r.agent_collisions / 4.0);
  EXPECT_DOUBLE_EQ(r.obstacle_collisions_per_agent, r.obstacle_collisions / 4.0);
}

// Each scenario event is measured until the next fires: the relocation at step 3 takes the
// target away from the held drones (lost at once, never regained in its span), the one at
// step 6 brings it back (never lost). The mean z offset of drones level with the target is 0.
TEST(EpisodeMetricsTest, EventResponsesAreMeasuredOverTheirSpans) {
  Scenario s = Hand(4, 40, {{20, 20, 20}});
  Event* away = s.add_events();
  away->set_step(3);
  Set(away->mutable_position(), {20, 20, 38});
  Event* back = s.add_events();
  back->set_step(6);
  Set(back->mutable_position(), {20, 20, 20});
  ValidateScenario(s, nullptr);
  World w(s, 1);
  Place(&w, {{24, 20, 20}, {16, 20, 20}, {20, 24, 20}, {20, 16, 20}});
  EpisodeMetrics m;
  m.Begin(w, 0);
  Fly(&w, &m, 10);
  const EpisodeResult r = m.Finish(w);
  ASSERT_EQ(r.events.size(), 2u);
  EXPECT_EQ(r.events[0].step, 3);
  EXPECT_EQ(r.events[0].lost_steps, 0);
  EXPECT_EQ(r.events[0].resurround_steps, -1);
  EXPECT_DOUBLE_EQ(r.events[0].surround, 0);
  EXPECT_NEAR(r.events[0].target_distance, std::sqrt(16.0f + 18 * 18), 1e-4);
  EXPECT_EQ(r.events[1].step, 6);
  EXPECT_EQ(r.events[1].lost_steps, -1);
  EXPECT_EQ(r.events[1].resurround_steps, 0);
  EXPECT_DOUBLE_EQ(r.events[1].surround, 1);
  EXPECT_NEAR(r.events[1].target_distance, 4, 1e-4);
  // One component for one cluster throughout: no regrouping was due.
  EXPECT_EQ(r.events[0].ungrouped_steps, -1);
  EXPECT_EQ(r.events[0].regroup_steps, 0);
  // Steps 1-2 and 6-10 level with the target, 3-5 18 below it.
  EXPECT_NEAR(r.mean_z_offset, -18.0 * 3 / 10, 1e-4);
  EXPECT_NE(r.ToJson().find("\"events\": [{\"step\": 3, \"lost_steps\": 0"), std::string::npos)
      << r.ToJson();
}

}  // namespace
}  // namespace swarm
