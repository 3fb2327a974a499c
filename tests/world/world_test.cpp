// Tests for world/world.h: sensors against analytic geometry, reward terms against the pure
// functions, determinism, respawns, action sanitising, observation layout and islands.
#include "world/world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "tests/world/refusal.h"
#include "world/metrics.h"
#include "world/scenario.h"
#include "world/scripted.h"
#include "world/sensing.h"

namespace swarm {
namespace {

void Set(swarm::Vec3* v, float x, float y, float z) {
  v->set_x(x);
  v->set_y(y);
  v->set_z(z);
}

// A valid scenario: `agents` agents in a cubic arena, one target placed at `target`.
Scenario BaseScenario(int agents, float arena, Vec3f target) {
  Scenario s;
  s.set_name("test");
  s.set_arena_size(arena);
  s.mutable_agents()->set_count(agents);
  s.mutable_targets()->set_count(1);
  Set(s.mutable_targets()->add_placed()->mutable_position(), target.x, target.y, target.z);
  return s;
}

Obstacle* AddBox(Scenario* s, Vec3f center, Vec3f size) {
  Obstacle* o = s->add_obstacles();
  o->set_shape(BOX);
  Set(o->mutable_center(), center.x, center.y, center.z);
  Set(o->mutable_size(), size.x, size.y, size.z);
  return o;
}

// Distance along the unit ray o + t d to the box [lo, hi] (slab method); -1 when it misses.
// The origin is outside the box.
float RayBox(Vec3f o, Vec3f d, Vec3f lo, Vec3f hi) {
  float t0 = 0, t1 = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (std::fabs(d[k]) < 1e-9f) {
      if (o[k] < lo[k] || o[k] > hi[k]) return -1;
      continue;
    }
    float ta = (lo[k] - o[k]) / d[k], tb = (hi[k] - o[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1 ? t0 : -1;
}

// (a) Every ToF reading equals the reading of the analytic ray-box hit.
TEST(WorldTest, TofReadingsMatchAnalyticRayBoxHits) {
  Scenario s = BaseScenario(1, 20, {3, 3, 3});
  s.mutable_sensing()->set_tof_sensors(64);
  s.mutable_sensing()->set_sensor_range(7);
  s.mutable_sensing()->set_tof_sees_arena(false);  // the box alone; the walls: the test below
  // Box x in [12, 14], y in [8.5, 12.5], z in [8, 11].
  AddBox(&s, {13, 10.5f, 9.5f}, {2, 4, 3});
  ValidateScenario(s, nullptr);
  World w(s, 1);
  ASSERT_EQ(w.tof_directions().size(), 64u);
  const std::vector<Vec3f> dirs = TofDirections(64);
  for (int j = 0; j < 64; ++j) EXPECT_EQ(w.tof_directions()[j], dirs[j]);

  const Vec3f lo{12, 8.5f, 8}, hi{14, 12.5f, 11};
  for (const Vec3f p :
       {Vec3f{10, 10, 10}, Vec3f{11, 14, 12}, Vec3f{13, 10.5f, 4.5f}, Vec3f{3, 3, 3}}) {
    w.SetAgentPosition(0, p);
    w.Sense();
    int hits = 0;
    for (int j = 0; j < 64; ++j) {
      const float t = RayBox(p, dirs[j], lo, hi);
      hits += t >= 0 && t < 7;
      EXPECT_NEAR(w.tof()[j], TofReading(t, 7), 1e-3f)
          << "sensor " << j << " from (" << p.x << "," << p.y << "," << p.z << "), hit at " << t;
    }
    // From (10, 10, 10) the near face x = 12 is 2 away and spans +-45 degrees: many hits.
    // From (3, 3, 3) the box is more than 7 away: none.
    if (p == Vec3f{10, 10, 10}) {
      EXPECT_GE(hits, 5);
    }
    if (p == Vec3f{3, 3, 3}) {
      EXPECT_EQ(hits, 0);
    }
    // Eq. 7 from the same readings.
    EXPECT_FLOAT_EQ(w.reward_terms().safety[0], SafetyReward(w.tof().subspan(0, 64)));
  }
}

// (b) Reward terms of a hand-placed configuration, no obstacles, D_s = 3, D_c = 9.
TEST(WorldTest, RewardTermsOfHandPlacedAgents) {
  Scenario s = BaseScenario(3, 30, {10, 10, 10});
  ValidateScenario(s, nullptr);
  World w(s, 1);
  w.SetAgentPosition(0, {10, 10, 13});    // 3 from the target
  w.SetAgentPosition(1, {10, 10, 19});    // 9 from the target, 6 from agent 0
  w.SetAgentPosition(2, {10, 10, 3.5f});  // 6.5 from the target, 9.5 from agent 0
  w.Sense();
  const RewardTerms& r = w.reward_terms();
  EXPECT_FLOAT_EQ(w.target_distance()[0], 3.0f);
  EXPECT_FLOAT_EQ(w.target_distance()[1], 9.0f);
  EXPECT_FLOAT_EQ(w.target_distance()[2], 6.5f);
  // Eq. 5: 1 - sigma(0) = 1; 1 - sigma(6/9) = 1 - 0.4 = 0.6; 1 - sigma(3.5/9) = 1 - 0.28.
  EXPECT_FLOAT_EQ(r.navigation[0], 1.0f);
  EXPECT_FLOAT_EQ(r.navigation[1], 0.6f);
  EXPECT_FLOAT_EQ(r.navigation[2], 0.72f);
  // Eq. 6: agents 0 and 1 see each other at 6: (1 - sigma(3/9)) / 3 = 0.25; agent 2 has no
  // one within 9 (9.5 and 15.5): -1.
  EXPECT_FLOAT_EQ(r.organisation[0], 0.25f);
  EXPECT_FLOAT_EQ(r.organisation[1], 0.25f);
  EXPECT_FLOAT_EQ(r.organisation[2], -1.0f);
  // Eq. 7: no obstacle, no reading: 1.
  for (int a = 0; a < 3; ++a) EXPECT_FLOAT_EQ(r.safety[a], 1.0f);
  // Eq. 8 with unit weights: 2.25, 1.85, 0.72; Eq. 9 with one swarm: their mean 1.606667.
  EXPECT_FLOAT_EQ(r.swarm[0], 2.25f);
  EXPECT_FLOAT_EQ(r.swarm[1], 1.85f);
  EXPECT_FLOAT_EQ(r.swarm[2], 0.72f);
  EXPECT_NEAR(r.multi_swarm, 4.82f / 3.0f, 1e-5f);
  // The pure functions agree on the same inputs.
  const RewardParams rp{9, 3};
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(r.navigation[a], NavigationReward(w.target_distance()[a], rp));
    EXPECT_EQ(r.organisation[a], OrganisationReward(w.agent_positions(), a, rp));
  }

  // Agent 2 moves to 2 from agent 0: both too close -> -1. Agent 1 then has neighbours at
  // 6 (0.75) and 4 (1 - sigma(1/9) = 0.9): (0.75 + 0.9) / 6 = 0.275. Agent 2 is 5 from the
  // target: 1 - sigma(2/9) = 9/11.
  w.SetAgentPosition(2, {10, 10, 15});
  w.Sense();
  EXPECT_FLOAT_EQ(r.organisation[0], -1.0f);
  EXPECT_FLOAT_EQ(r.organisation[2], -1.0f);
  EXPECT_FLOAT_EQ(r.organisation[1], 0.275f);
  EXPECT_FLOAT_EQ(r.navigation[2], 9.0f / 11.0f);
}

// The rays see the arena's walls (the paper's outer boundary) as they see obstacles, but R_s
// (Eq. 7) pays only for the obstacles: leaving the arena has its own penalty.
TEST(WorldTest, TofSeesTheArenaWallsWhichSafetyDoesNotCount) {
  Scenario s = BaseScenario(1, 20, {10, 10, 10});
  s.mutable_sensing()->set_sensor_range(7);
  s.mutable_sensing()->set_tof_sensors(64);
  AddBox(&s, {13, 10.5f, 9.5f}, {2, 4, 3});  // x in [12, 14]
  ValidateScenario(s, nullptr);
  const std::vector<Vec3f> dirs = TofDirections(64);
  World w(s, 1);
  // 2 from the wall x = 0, far from the box: each ray reads the plane it leaves through.
  const Vec3f p{2, 10, 10};
  w.SetAgentPosition(0, p);
  w.Sense();
  int hits = 0;
  for (int j = 0; j < 64; ++j) {
    float t = 7;
    for (int k = 0; k < 3; ++k) {
      if (dirs[j][k] > 0) t = std::min(t, (20 - p[k]) / dirs[j][k]);
      if (dirs[j][k] < 0) t = std::min(t, -p[k] / dirs[j][k]);
    }
    EXPECT_NEAR(w.tof()[j], TofReading(t, 7), 1e-5f) << "sensor " << j;
    hits += t < 7;
  }
  EXPECT_GE(hits, 10);
  EXPECT_EQ(w.reward_terms().safety[0], 1.0f);  // no obstacle in range
  // 5 above the floor z = 0 and 3.6 from the box: both are seen, only the box makes Eq. 7
  // (as a world whose rays are blind to the walls reads it).
  Scenario blind = s;
  blind.mutable_sensing()->set_tof_sees_arena(false);
  World b(blind, 1);
  for (World* x : {&w, &b}) {
    x->SetAgentPosition(0, {10, 10, 5});
    x->Sense();
  }
  int floor_hits = 0;
  for (int j = 0; j < 64; ++j) {
    EXPECT_GE(w.tof()[j], b.tof()[j]) << "sensor " << j;
    floor_hits += w.tof()[j] > b.tof()[j];
  }
  EXPECT_GE(floor_hits, 5);
  EXPECT_FLOAT_EQ(w.reward_terms().safety[0], SafetyReward(b.tof().subspan(0, 64)));
  EXPECT_LT(w.reward_terms().safety[0], 1.0f);
}

// (b) Behind a wall the navigation term uses the geodesic distance, and safety the ToF.
TEST(WorldTest, RewardTermsUseGeodesicDistanceAndTof) {
  Scenario s = BaseScenario(2, 20, {15, 5, 10});
  s.set_voxel_size(0.5f);
  s.mutable_sensing()->set_tof_sees_arena(false);  // the wall's readings alone
  // Wall x in [9.5, 10.5], y in [0, 16], full height; open above y = 16.
  AddBox(&s, {10, 8, 10}, {1, 16, 20});
  ValidateScenario(s, nullptr);
  World w(s, 1);
  w.SetAgentPosition(0, {5, 5, 10});   // behind the wall
  w.SetAgentPosition(1, {14, 5, 10});  // in sight of the target, 1 away
  w.Sense();
  // Round the wall's end, inflated by the radius 0.5: the free voxel centres next to it are
  // x = 9.25 and 10.75 at y >= 16.75, so from the agent's voxel centre (5.25, 5.25) to the
  // source's (15.25, 5.25) the way is at least sqrt(4^2 + 11.5^2) + 1.5 + sqrt(4.5^2 +
  // 11.5^2) = 12.18 + 1.5 + 12.35 = 26.0, times 0.98 for the grid metric: > 25.
  // Euclidean: 10.
  EXPECT_GT(w.target_distance()[0], 25.0f);
  EXPECT_FLOAT_EQ(w.target_distance()[1], 1.0f);
  const RewardParams rp{9, 3};
  EXPECT_EQ(w.reward_terms().navigation[0], NavigationReward(w.target_distance()[0], rp));
  EXPECT_LT(w.reward_terms().navigation[0], NavigationReward(10.0f, rp));
  // The direction P leads towards the open end, not straight through the wall (+x).
  EXPECT_GT(w.target_direction()[0].y, 0.5f);
  // Agent 0 faces the wall 4.5 away: some sensors read, and Eq. 7 uses them.
  const int j = s.sensing().tof_sensors();
  const auto row = w.tof().subspan(0, j);
  EXPECT_GT(*std::max_element(row.begin(), row.end()), 0.0f);
  EXPECT_FLOAT_EQ(w.reward_terms().safety[0], SafetyReward(row));
  EXPECT_LT(w.reward_terms().safety[0], 1.0f);
}

// A scenario with everything random: obstacles (some moving), moving targets, random ticks.
Scenario BusyScenario() {
  Scenario s;
  s.set_name("busy");
  s.set_arena_size(20);
  s.mutable_agents()->set_count(8);
  RandomObstacles* r = s.mutable_random_obstacles();
  r->set_count(6);
  r->set_min_size(1);
  r->set_max_size(4);
  r->set_moving_fraction(0.5f);
  r->mutable_motion()->set_pattern(Motion::OSCILLATE);
  r->mutable_motion()->set_amplitude(2);
  r->mutable_motion()->set_period(5);
  Targets* t = s.mutable_targets();
  t->set_count(2);
  t->mutable_motion()->set_pattern(Motion::RANDOM_WAYPOINTS);
  t->mutable_motion()->set_speed(2);
  t->mutable_random_tick()->set_enabled(true);
  t->mutable_random_tick()->set_period(50);
  t->mutable_random_tick()->set_threshold(0.5f);
  s.set_episode_steps(900);
  return s;
}

bool SamePositions(const World& a, const World& b) {
  return a.agent_positions().size() == b.agent_positions().size() &&
         std::memcmp(a.agent_positions().data(), b.agent_positions().data(),
                     a.agent_positions().size_bytes()) == 0;
}

// (c) Same scenario and seed: bit-identical trajectories; another seed: a different one.
TEST(WorldTest, DeterministicForSameSeed) {
  const Scenario s = BusyScenario();
  ValidateScenario(s, nullptr);
  World a(s, 42), b(s, 42), c(s, 43);
  const int n = a.num_agents();
  std::vector<float> act_a(3 * n), act_b(3 * n), act_c(3 * n);
  std::vector<float> obs_a(n * a.obs_size()), obs_b(obs_a.size()), obs_c(obs_a.size());
  std::vector<float> rew_a(n), rew_b(n), rew_c(n);
  ASSERT_TRUE(SamePositions(a, b));
  EXPECT_FALSE(SamePositions(a, c));
  const Vec3f target_start = a.target_positions()[0];
  int moving = 0;
  for (const auto& o : a.obstacles()) moving += o.moving;
  const Vec3f obstacle_start = a.obstacles()[0].geom.center;
  int differ_from_c = 0;
  bool done = false;
  for (int step = 1; step <= 900; ++step) {
    ScriptedActions(a, act_a);
    ScriptedActions(b, act_b);
    ScriptedActions(c, act_c);
    ASSERT_EQ(std::memcmp(act_a.data(), act_b.data(), act_a.size() * sizeof(float)), 0) << step;
    done = a.Step(act_a, obs_a, rew_a);
    EXPECT_EQ(b.Step(act_b, obs_b, rew_b), done);
    c.Step(act_c, obs_c, rew_c);
    ASSERT_TRUE(SamePositions(a, b)) << "step " << step;
    ASSERT_EQ(std::memcmp(obs_a.data(), obs_b.data(), obs_a.size() * sizeof(float)), 0) << step;
    ASSERT_EQ(std::memcmp(rew_a.data(), rew_b.data(), rew_a.size() * sizeof(float)), 0) << step;
    differ_from_c += !SamePositions(a, c);
  }
  EXPECT_TRUE(done);  // episode_steps = 900
  EXPECT_EQ(a.step(), 900);
  EXPECT_EQ(differ_from_c, 900);
  // The run exercised the random parts: the targets moved, and so did moving obstacles.
  EXPECT_GT(Distance(a.target_positions()[0], target_start), 0.0f);
  if (a.obstacles()[0].moving) {
    EXPECT_NE(a.obstacles()[0].geom.center, obstacle_start);
  }
  EXPECT_GT(moving, 0);
}

TEST(WorldTest, ResetRedrawsButStaysDeterministic) {
  const Scenario s = BusyScenario();
  World a(s, 7), b(s, 7);
  a.Reset();
  b.Reset();
  EXPECT_TRUE(SamePositions(a, b));
  EXPECT_EQ(a.step(), 0);
}

// (d) An agent outside the arena pays the exit penalty and is respawned inside.
TEST(WorldTest, OutOfArenaPenaltyAndRespawn) {
  Scenario s = BaseScenario(1, 20, {10, 10, 10});
  s.mutable_rewards()->set_out_of_arena_penalty(-2.5f);
  s.mutable_rewards()->set_obstacle_collision_penalty(-3.0f);
  ValidateScenario(s, nullptr);
  World w(s, 1);
  w.SetAgentPosition(0, {-2, 10, 10});
  std::vector<float> actions(3, 0.0f), obs(w.obs_size()), rewards(1);
  w.Step(actions, obs, rewards);
  EXPECT_EQ(w.events().exits, 1);
  EXPECT_EQ(w.events().obstacle_collisions, 0);
  EXPECT_FLOAT_EQ(w.reward_terms().penalty[0], -2.5f);
  EXPECT_FLOAT_EQ(rewards[0], w.reward_terms().swarm[0] - 2.5f);
  const Vec3f p = w.agent_positions()[0];
  for (int k = 0; k < 3; ++k) {
    EXPECT_GE(p[k], 0.0f);
    EXPECT_LE(p[k], 20.0f);
  }
  // Next step, inside: no penalty.
  w.Step(actions, obs, rewards);
  EXPECT_EQ(w.events().exits, 0);
  EXPECT_EQ(w.reward_terms().penalty[0], 0.0f);
}

// With agents.respawn_box, a respawn lands there, not in the spawn box (here the arena).
TEST(WorldTest, RespawnsLandInTheRespawnBox) {
  Scenario s = BaseScenario(1, 20, {10, 10, 10});
  Box* box = s.mutable_agents()->mutable_respawn_box();
  Set(box->mutable_min(), 2, 3, 4);
  Set(box->mutable_max(), 5, 6, 7);
  ValidateScenario(s, nullptr);
  World w(s, 1);
  std::vector<float> actions(3, 0.0f), obs(w.obs_size()), rewards(1);
  for (int i = 0; i < 20; ++i) {
    w.SetAgentPosition(0, {10, 10, 21});
    w.Step(actions, obs, rewards);
    ASSERT_EQ(w.events().exits, 1);
    const Vec3f p = w.agent_positions()[0];
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(p[k], 2.0f + k);
      EXPECT_LE(p[k], 5.0f + k);
    }
  }
  s.mutable_agents()->mutable_respawn_box()->mutable_max()->set_y(1);  // below min.y
  EXPECT_NE(testing::Refusal(s).find("agents.respawn_box.max.y"), std::string::npos)
      << testing::Refusal(s);
}

// (d) An agent driven into an obstacle pays the collision penalty and is respawned.
TEST(WorldTest, ObstacleCollisionPenaltyAndRespawn) {
  Scenario s = BaseScenario(1, 20, {3, 3, 3});
  s.mutable_rewards()->set_obstacle_collision_penalty(-3.0f);
  AddBox(&s, {10, 10, 10}, {4, 4, 4});  // face x = 8
  ValidateScenario(s, nullptr);
  World w(s, 1);
  const ShapeGeom box = MakeShape(BOX, {10, 10, 10}, {4, 4, 4});
  w.SetAgentPosition(0, {7, 10, 10});  // surface 0.5 from the face
  std::vector<float> actions = {1, 0, 0}, obs(w.obs_size()), rewards(1);
  int hit_step = -1;
  for (int step = 1; step <= 40 && hit_step < 0; ++step) {
    w.Step(actions, obs, rewards);
    if (w.events().obstacle_collisions > 0) hit_step = step;
  }
  // At the saturated acceleration 12 (v_cmd 6, tau 0.1 -> 60, saturated), semi-implicit
  // Euler covers 12 * 0.02^2 * n (n + 1) / 2 = 0.0024 n (n + 1) >= 0.5 at n = 14; Bullet
  // sees the contact at the next step's collision pass.
  ASSERT_GE(hit_step, 12);
  ASSERT_LE(hit_step, 17);
  EXPECT_FLOAT_EQ(w.reward_terms().penalty[0], -3.0f);
  EXPECT_FLOAT_EQ(rewards[0], w.reward_terms().swarm[0] - 3.0f);
  // Respawned at a free position: clearance radius + 0.1 from the box.
  EXPECT_GE(DistanceToShape(box, w.agent_positions()[0]), 0.6f - 1e-4f);
  EXPECT_EQ(w.agent_velocities()[0], Vec3f{});
}

// Not in the paper: rewards.closing_weight takes the danger of closing in on the box off the
// reward: ClosingDanger of the agent's own readings and velocity, more the faster it flies at
// the box; off (the default) the term is 0.
TEST(WorldTest, ClosingWeightPaysForTheSpeedTowardsAnObstacle) {
  auto danger_after = [](float weight, float action, float* reward_drop) {
    Scenario s = BaseScenario(1, 20, {3, 3, 3});
    s.mutable_rewards()->set_closing_weight(weight);
    AddBox(&s, {10, 10, 10}, {4, 4, 4});  // face x = 8
    ValidateScenario(s, nullptr);
    World w(s, 1);
    w.SetAgentPosition(0, {6.5f, 10, 10});  // surface 1 from the face
    std::vector<float> actions = {action, 0, 0}, obs(w.obs_size()), rewards(1);
    for (int step = 0; step < 8; ++step) w.Step(actions, obs, rewards);
    const RewardTerms& t = w.reward_terms();
    *reward_drop = t.swarm[0] + t.penalty[0] - rewards[0];
    if (weight > 0) {
      EXPECT_FLOAT_EQ(t.closing[0],
                      ClosingDanger(w.tof(), w.tof_directions(), s.sensing().sensor_range(),
                                    w.agent_velocities()[0], s.agents().radius(),
                                    s.rewards().closing_horizon()));
    }
    return t.closing[0];
  };
  float drop_fast = 0, drop_slow = 0, drop_off = 0, drop_away = 0;
  const float fast = danger_after(2, 1, &drop_fast), slow = danger_after(2, 0.3f, &drop_slow);
  EXPECT_GT(slow, 0.0f);
  EXPECT_GT(fast, slow);
  EXPECT_NEAR(drop_fast, 2 * fast, 1e-5f);
  EXPECT_NEAR(drop_slow, 2 * slow, 1e-5f);
  EXPECT_EQ(danger_after(0, 1, &drop_off), 0.0f);
  EXPECT_EQ(drop_off, 0.0f);
  EXPECT_EQ(danger_after(2, -1, &drop_away), 0.0f);
}

TEST(WorldTest, ObstacleCollisionWithoutRespawnKeepsAgent) {
  Scenario s = BaseScenario(1, 20, {3, 3, 3});
  s.mutable_rewards()->set_respawn_on_obstacle_collision(false);
  AddBox(&s, {10, 10, 10}, {4, 4, 4});
  ValidateScenario(s, nullptr);
  World w(s, 1);
  const ShapeGeom box = MakeShape(BOX, {10, 10, 10}, {4, 4, 4});
  w.SetAgentPosition(0, {7, 10, 10});
  std::vector<float> actions = {1, 0, 0}, obs(w.obs_size()), rewards(1);
  int collisions = 0;
  for (int step = 1; step <= 40; ++step) {
    w.Step(actions, obs, rewards);
    collisions += w.events().obstacle_collisions;
  }
  EXPECT_GT(collisions, 0);
  EXPECT_EQ(w.reward_terms().penalty[0], -1.0f);  // default penalty, still touching
  // Pressed against the face x = 8: centre within a few hundredths of 7.5.
  EXPECT_LT(DistanceToShape(box, w.agent_positions()[0]), 0.55f);
  EXPECT_GT(w.agent_positions()[0].x, 7.3f);
}

// (e) Actions are clamped to [-1, 1] and NaN counts as 0.
TEST(WorldTest, StepClampsActionsAndZeroesNan) {
  Scenario s = BaseScenario(3, 20, {10, 10, 10});
  ValidateScenario(s, nullptr);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  {
    World a(s, 5), b(s, 5);
    std::vector<float> wild = {5, -7, 1e30f, -2, 3, 0.5f, 1.5f, -1.5f, -0.25f};
    std::vector<float> tame = {1, -1, 1, -1, 1, 0.5f, 1, -1, -0.25f};
    std::vector<float> obs_a(3 * a.obs_size()), obs_b(obs_a.size()), rew_a(3), rew_b(3);
    for (int step = 0; step < 5; ++step) {
      a.Step(wild, obs_a, rew_a);
      b.Step(tame, obs_b, rew_b);
      ASSERT_TRUE(SamePositions(a, b)) << step;
    }
    // Commanded speed is capped at max_speed (6).
    for (const Vec3f& v : a.agent_velocities()) EXPECT_LE(Norm(v), 6.0f * std::sqrt(3.0f) + 1e-3f);
  }
  {
    World a(s, 5), b(s, 5);
    std::vector<float> bad = {nan, nan, nan, 0.5f, nan, -0.5f, nan, 1, nan};
    std::vector<float> good = {0, 0, 0, 0.5f, 0, -0.5f, 0, 1, 0};
    std::vector<float> obs_a(3 * a.obs_size()), obs_b(obs_a.size()), rew_a(3), rew_b(3);
    for (int step = 0; step < 5; ++step) {
      a.Step(bad, obs_a, rew_a);
      b.Step(good, obs_b, rew_b);
      ASSERT_TRUE(SamePositions(a, b)) << step;
      for (const float o : obs_a) ASSERT_TRUE(std::isfinite(o)) << step;
      for (const float r : rew_a) ASSERT_TRUE(std::isfinite(r)) << step;
    }
    EXPECT_EQ(std::memcmp(obs_a.data(), obs_b.data(), obs_a.size() * sizeof(float)), 0);
  }
}

// (f) Observation layout: P (3), sigma code (1), HVC (3K), ToF (J), velocity (3), the offsets
// to the N nearest neighbours (3N).
TEST(WorldTest, ObservationLayout) {
  Scenario s = BaseScenario(4, 20, {15, 10, 10});
  s.mutable_sensing()->set_histogram_bins(8);
  s.mutable_sensing()->set_tof_sensors(10);
  s.mutable_sensing()->set_nearest_neighbours(2);
  AddBox(&s, {10, 10, 10}, {1, 12, 12});
  ValidateScenario(s, nullptr);
  World w(s, 3);
  const int k = 8, j = 10, n = 4, nn = 2;
  ASSERT_EQ(w.obs_size(), 3 + 1 + 3 * k + j + 3 + 3 * nn);  // 47
  ASSERT_EQ(ObservationSize(s), 47);
  w.SetAgentPosition(0, {5, 10, 10});
  w.SetAgentPosition(1, {7, 11, 9});
  w.SetAgentPosition(2, {8.5f, 8, 10});  // 1 from the wall: ToF reads
  w.SetAgentPosition(3, {16, 12, 12});
  w.Sense();
  std::vector<float> actions(3 * n), obs(n * w.obs_size()), rewards(n);
  for (int step = 0; step < 3; ++step) {
    ScriptedActions(w, actions);
    w.Step(actions, obs, rewards);
  }
  const float dc = s.sensing().comm_radius(), vmax = s.agents().max_speed();
  bool any_tof = false, any_velocity = false, any_neighbour = false;
  for (int a = 0; a < n; ++a) {
    const float* o = &obs[a * w.obs_size()];
    EXPECT_EQ(o[0], w.target_direction()[a].x);
    EXPECT_EQ(o[1], w.target_direction()[a].y);
    EXPECT_EQ(o[2], w.target_direction()[a].z);
    EXPECT_NEAR(Norm(w.target_direction()[a]), 1.0f, 1e-4f);
    EXPECT_FLOAT_EQ(o[3], PaperSigmoid(w.target_distance()[a] / dc));
    std::vector<float> hvc(3 * k);
    HvcHistogram(w.agent_positions(), a, HvcParams{k, dc, n - 1}, hvc);
    for (int i = 0; i < 3 * k; ++i) EXPECT_FLOAT_EQ(o[4 + i], hvc[i]) << a << " hvc " << i;
    for (int i = 0; i < j; ++i) {
      EXPECT_EQ(o[4 + 3 * k + i], w.tof()[a * j + i]) << a << " tof " << i;
      any_tof |= o[4 + 3 * k + i] > 0;
    }
    const Vec3f v = w.agent_velocities()[a];
    EXPECT_FLOAT_EQ(o[4 + 3 * k + j + 0], v.x / vmax);
    EXPECT_FLOAT_EQ(o[4 + 3 * k + j + 1], v.y / vmax);
    EXPECT_FLOAT_EQ(o[4 + 3 * k + j + 2], v.z / vmax);
    any_velocity |= Norm(v) > 0;
    std::vector<float> near(3 * nn);
    NearestOffsets(w.agent_positions(), a, dc, near);
    for (int i = 0; i < 3 * nn; ++i) {
      EXPECT_FLOAT_EQ(o[4 + 3 * k + j + 3 + i], near[i]) << a << " neighbour " << i;
      any_neighbour |= near[i] != 0;
    }
  }
  EXPECT_TRUE(any_tof);
  EXPECT_TRUE(any_velocity);
  EXPECT_TRUE(any_neighbour);
  // Observe() writes what Step() wrote.
  std::vector<float> again(obs.size());
  w.Observe(again);
  EXPECT_EQ(std::memcmp(again.data(), obs.data(), obs.size() * sizeof(float)), 0);
}

// Surround shares: with D_s = 3 and D_c = 9 around the target at (20, 20, 20), one agent
// closer than D_s, two in the band (one on each edge) and one beyond D_c; the episode's
// shares are the means over the recorded steps.
TEST(WorldTest, SurroundSharesSplitTooCloseBandAndTooFar) {
  Scenario s = BaseScenario(4, 40, {20, 20, 20});
  ValidateScenario(s, nullptr);
  World w(s, 1);
  const Vec3f at[] = {{21, 20, 20}, {23, 20, 20}, {20, 29, 20}, {20, 20, 30}};
  auto place = [&](float far_x) {
    for (int a = 0; a < 4; ++a) w.SetAgentPosition(a, at[a]);
    w.SetAgentPosition(3, {far_x, 20, 20});
    w.Sense();
  };
  place(30);
  const SurroundShares now = SurroundSharesOf(w);
  EXPECT_DOUBLE_EQ(now.too_close, 0.25);
  EXPECT_DOUBLE_EQ(now.surround, 0.5);
  EXPECT_DOUBLE_EQ(now.too_far, 0.25);
  EXPECT_DOUBLE_EQ(SurroundFraction(w), 0.5);
  // Two steps as above, then two with the far agent brought into the band.
  EpisodeMetrics m;
  m.Begin(w, 0);
  for (const float x : {30.0f, 30.0f, 25.0f, 25.0f}) {
    place(x);
    m.Record(w);
  }
  const EpisodeResult r = m.Finish(w);
  EXPECT_DOUBLE_EQ(r.too_close_fraction, 0.25);
  EXPECT_DOUBLE_EQ(r.surround_fraction, 0.625);
  EXPECT_DOUBLE_EQ(r.too_far_fraction, 0.125);
  EXPECT_NE(r.ToJson().find("\"too_far_fraction\": 0.125"), std::string::npos) << r.ToJson();
}

Scenario TwoTargets(Vec3f t0, Vec3f t1) {
  Scenario s;
  s.set_name("islands");
  s.set_arena_size(50);
  s.set_voxel_size(1);
  s.mutable_agents()->set_count(9);
  s.mutable_targets()->set_count(2);
  Set(s.mutable_targets()->add_placed()->mutable_position(), t0.x, t0.y, t0.z);
  Set(s.mutable_targets()->add_placed()->mutable_position(), t1.x, t1.y, t1.z);
  return s;
}

std::vector<int> ClusterCounts(const World& w) {
  std::vector<int> counts(w.num_clusters(), 0);
  for (const int c : w.agent_cluster()) {
    EXPECT_GE(c, 0);
    EXPECT_LT(c, w.num_clusters());
    if (c >= 0 && c < w.num_clusters()) ++counts[c];
  }
  return counts;
}

void ExpectAgentsTrackTheirCluster(const World& w) {
  for (int a = 0; a < w.num_agents(); ++a)
    EXPECT_EQ(w.target_cluster()[w.agent_target()[a]], w.agent_cluster()[a]) << "agent " << a;
}

// (g) Exp. 5b-like: far targets split the swarm in two balanced halves; close ones merge.
TEST(WorldTest, IslandsSplitFarTargetsAndMergeCloseOnes) {
  // 40 apart > cluster_distance 18: two clusters of one target; 9 agents -> 4 r 1 each,
  // tie to the lower index: {5, 4}.
  {
    const Scenario s = TwoTargets({5, 25, 25}, {45, 25, 25});
    ValidateScenario(s, nullptr);
    World w(s, 1);
    EXPECT_EQ(w.num_clusters(), 2);
    EXPECT_EQ(w.target_cluster()[0], 0);
    EXPECT_EQ(w.target_cluster()[1], 1);
    EXPECT_EQ(ClusterCounts(w), (std::vector<int>{5, 4}));
    ExpectAgentsTrackTheirCluster(w);
    // Merge: the second target comes within 6 of the first; split again when it leaves.
    w.SetTargetPosition(1, {11, 25, 25});
    w.Sense();
    EXPECT_EQ(w.num_clusters(), 1);
    EXPECT_EQ(ClusterCounts(w), (std::vector<int>{9}));
    w.SetTargetPosition(1, {45, 25, 25});
    w.Sense();
    EXPECT_EQ(w.num_clusters(), 2);
    const std::vector<int> counts = ClusterCounts(w);
    ASSERT_EQ(counts.size(), 2u);
    EXPECT_LE(std::abs(counts[0] - counts[1]), 1);
    ExpectAgentsTrackTheirCluster(w);
  }
  // 6 apart: one cluster, everyone in it.
  {
    const Scenario s = TwoTargets({22, 25, 25}, {28, 25, 25});
    World w(s, 1);
    EXPECT_EQ(w.num_clusters(), 1);
    EXPECT_EQ(w.target_cluster()[0], 0);
    EXPECT_EQ(w.target_cluster()[1], 0);
    EXPECT_EQ(ClusterCounts(w), (std::vector<int>{9}));
    ExpectAgentsTrackTheirCluster(w);
  }
}

// Islands use geodesic costs: 10 apart in a straight line, but on both sides of a wall that
// closes the arena off, the targets cannot share a cluster.
TEST(WorldTest, IslandsSeparateTargetsSplitByAWall) {
  Scenario s = TwoTargets({20, 25, 25}, {30, 25, 25});
  {
    World w(s, 1);
    EXPECT_EQ(w.num_clusters(), 1);  // Euclidean 10 < 18
  }
  AddBox(&s, {25, 25, 25}, {2, 50, 50});
  ValidateScenario(s, nullptr);
  World w(s, 1);
  EXPECT_EQ(w.num_clusters(), 2);
  EXPECT_EQ(ClusterCounts(w), (std::vector<int>{5, 4}));
}

// A navigation field is kept while its target stays within max(voxel, 10% of the agent's
// distance) of the field's source (idl/scenario.proto, Islands.cost_staleness comment), and
// restarted once the target moves farther.
TEST(WorldTest, NavigationFieldRestartsOnceTheTargetMovesBeyondTolerance) {
  Scenario s = BaseScenario(1, 20, {15, 5, 10});
  s.set_voxel_size(0.5f);
  AddBox(&s, {10, 8, 10}, {1, 16, 20});  // wall x in [9.5, 10.5], y in [0, 16]
  ValidateScenario(s, nullptr);
  const Vec3f agent{1, 1, 10};  // 14.6 from the target: tolerance 1.46
  auto fresh_distance = [&](const Vec3f& t) {
    Scenario s1 = s;
    Set(s1.mutable_targets()->mutable_placed(0)->mutable_position(), t.x, t.y, t.z);
    World fresh(s1, 1);
    fresh.SetAgentPosition(0, agent);
    fresh.Sense();
    return fresh.target_distance()[0];
  };
  World moved(s, 1);
  moved.SetAgentPosition(0, agent);
  moved.Sense();
  const float before = moved.target_distance()[0];
  const int64_t updates = moved.geodesic_updates();

  // 1.4 along -y (inside the tolerance): the field is kept, so the distance is unchanged and
  // off from a fresh field by at most the move.
  const Vec3f t1{15, 3.6f, 10};
  moved.SetTargetPosition(0, t1);
  moved.Sense();
  EXPECT_EQ(moved.geodesic_updates(), updates);
  EXPECT_NEAR(moved.target_distance()[0], before, 0.05f);
  // The last leg of the way, from (11, 16.5) down to the target, runs along (4, -12.9):
  // moving the target 1.4 along -y lengthens it by 1.4 * 12.9 / 13.5 = 1.34.
  EXPECT_GT(fresh_distance(t1), before + 1.0f);
  EXPECT_LE(std::fabs(moved.target_distance()[0] - fresh_distance(t1)), 1.4f + 0.5f);

  // 3 along -y from the original source (beyond the tolerance): restarted, exact again.
  const Vec3f t2{15, 2.0f, 10};
  moved.SetTargetPosition(0, t2);
  moved.Sense();
  EXPECT_GT(moved.geodesic_updates(), updates);
  EXPECT_NEAR(moved.target_distance()[0], fresh_distance(t2), 0.05f);
}

// Two agents driven into each other pay the agent-collision penalty when contact starts.
TEST(WorldTest, AgentCollisionPenaltyOnNewContact) {
  Scenario s = BaseScenario(2, 20, {10, 3, 3});
  s.mutable_rewards()->set_agent_collision_penalty(-4.0f);
  ValidateScenario(s, nullptr);
  World w(s, 1);
  w.SetAgentPosition(0, {8, 10, 10});
  w.SetAgentPosition(1, {12, 10, 10});
  std::vector<float> actions = {1, 0, 0, -1, 0, 0}, obs(2 * w.obs_size()), rewards(2);
  int first = -1;
  for (int step = 1; step <= 40 && first < 0; ++step) {
    w.Step(actions, obs, rewards);
    if (w.events().agent_collisions > 0) first = step;
  }
  // Each closes 1.5 of the 3 between the surfaces: 0.0024 n (n + 1) >= 1.5 at n = 25, seen
  // at the next step's collision pass.
  ASSERT_GE(first, 23);
  ASSERT_LE(first, 28);
  EXPECT_EQ(w.events().agent_collisions, 2);
  EXPECT_FLOAT_EQ(w.reward_terms().penalty[0], -4.0f);
  EXPECT_FLOAT_EQ(w.reward_terms().penalty[1], -4.0f);
  EXPECT_FLOAT_EQ(rewards[1], w.reward_terms().swarm[1] - 4.0f);
  EXPECT_EQ(w.events().obstacle_collisions, 0);
}

// Target motion patterns at time t = step * dt (dt = 0.02).
TEST(WorldTest, TargetMotionFollowsPattern) {
  Scenario s = BaseScenario(1, 20, {10, 10, 10});
  s.mutable_targets()->set_count(2);
  // Target 0: waypoint 8 above at speed 2: 0.04 per step, 2.0 after 50 steps.
  Motion* m0 = s.mutable_targets()->mutable_placed(0)->mutable_motion();
  m0->set_pattern(Motion::WAYPOINTS);
  m0->set_speed(2);
  Set(m0->add_waypoints(), 10, 10, 18);
  // Target 1: oscillates along y with amplitude 3 and period 2: after 25 steps t = 0.5,
  // sin(2 pi 0.5 / 2) = 1, so it is at start + 3 y.
  Target* t1 = s.mutable_targets()->add_placed();
  Set(t1->mutable_position(), 5, 5, 5);
  Motion* m1 = t1->mutable_motion();
  m1->set_pattern(Motion::OSCILLATE);
  m1->set_amplitude(3);
  m1->set_period(2);
  Set(m1->mutable_axis(), 0, 1, 0);
  ValidateScenario(s, nullptr);
  World w(s, 1);
  std::vector<float> actions(3, 0.0f), obs(w.obs_size()), rewards(1);
  for (int step = 1; step <= 25; ++step) w.Step(actions, obs, rewards);
  EXPECT_NEAR(w.target_positions()[0].z, 11.0f, 1e-4f);  // 25 * 0.04
  EXPECT_NEAR(w.target_positions()[1].x, 5.0f, 1e-5f);
  EXPECT_NEAR(w.target_positions()[1].y, 8.0f, 1e-4f);
  for (int step = 26; step <= 50; ++step) w.Step(actions, obs, rewards);
  EXPECT_NEAR(w.target_positions()[0].x, 10.0f, 1e-5f);
  EXPECT_NEAR(w.target_positions()[0].z, 12.0f, 1e-4f);  // 50 * 0.04
  // t = 1: sin(pi) = 0, back at the start.
  EXPECT_NEAR(w.target_positions()[1].y, 5.0f, 1e-4f);
}

// Fixed random obstacles are drawn once from the seed and kept across resets.
TEST(WorldTest, FixedRandomObstaclesSurviveReset) {
  Scenario s = BaseScenario(2, 20, {1, 1, 1});
  s.mutable_random_obstacles()->set_count(4);
  s.mutable_random_obstacles()->set_min_size(1);
  s.mutable_random_obstacles()->set_max_size(3);
  auto centres = [](const World& w) {
    std::vector<Vec3f> c;
    for (const auto& o : w.obstacles()) c.push_back(o.geom.center);
    return c;
  };
  s.mutable_random_obstacles()->set_fixed(true);
  World fixed(s, 9);
  const std::vector<Vec3f> first = centres(fixed);
  ASSERT_EQ(first.size(), 4u);
  fixed.Reset();
  EXPECT_EQ(centres(fixed), first);
  s.mutable_random_obstacles()->set_fixed(false);
  World redrawn(s, 9);
  const std::vector<Vec3f> before = centres(redrawn);
  redrawn.Reset();
  EXPECT_NE(centres(redrawn), before);
}

TEST(WorldTest, EuclideanMetricIgnoresWalls) {
  Scenario s = BaseScenario(1, 20, {15, 5, 10});
  s.set_distance(EUCLIDEAN);
  AddBox(&s, {10, 8, 10}, {1, 16, 20});
  World w(s, 1);
  w.SetAgentPosition(0, {5, 5, 10});
  w.Sense();
  EXPECT_FLOAT_EQ(w.target_distance()[0], 10.0f);
  EXPECT_NEAR(w.target_direction()[0].x, 1.0f, 1e-6f);
}

}  // namespace
}  // namespace swarm
