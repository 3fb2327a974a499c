// Tests for scenario events (Scenario.events in idl/scenario.proto, World::FireEvents): each
// kind of change, both triggers, their order, and the checks on a scenario's events.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/world/refusal.h"
#include "world/metrics.h"
#include "world/scenario.h"
#include "world/scripted.h"
#include "world/world.h"

namespace swarm {
namespace {

void Set(swarm::Vec3* v, Vec3f p) { v->set_x(p.x), v->set_y(p.y), v->set_z(p.z); }

// `agents` drones in a 40-unit arena with one target placed at (20, 20, 20).
Scenario Base(int agents) {
  Scenario s;
  s.set_name("events");
  s.set_arena_size(40);
  s.mutable_agents()->set_count(agents);
  s.mutable_sensing()->set_tof_sensors(6);
  s.mutable_targets()->set_count(1);
  Set(s.mutable_targets()->add_placed()->mutable_position(), {20, 20, 20});
  s.set_episode_steps(2000);
  return s;
}

// Steps the world with the scripted controller until `until` holds or `max_steps` pass;
// returns the number of steps taken.
template <class Fn>
int StepUntil(World* w, int max_steps, Fn&& until) {
  const int n = w->num_agents();
  std::vector<float> actions(3 * n), obs(static_cast<size_t>(n) * w->obs_size()), rewards(n);
  for (int i = 1; i <= max_steps; ++i) {
    ScriptedActions(*w, actions);
    w->Step(actions, obs, rewards);
    if (until(*w)) return i;
  }
  return max_steps;
}

TEST(Events, RelocateAtAStep) {
  Scenario s = Base(2);
  Event* e = s.add_events();
  e->set_step(30);
  Set(e->mutable_position(), {5, 6, 7});
  ValidateScenario(s, nullptr);
  World w(s, 1);
  int fired_at = -1;
  StepUntil(&w, 40, [&](const World& x) {
    if (x.events().scheduled > 0) fired_at = x.step();
    return false;
  });
  EXPECT_EQ(fired_at, 30);
  EXPECT_EQ(w.target_positions()[0], (Vec3f{5, 6, 7}));
  w.Reset();  // events start over at reset
  EXPECT_EQ(w.target_positions()[0], (Vec3f{20, 20, 20}));
  StepUntil(&w, 30, [](const World&) { return false; });
  EXPECT_EQ(w.target_positions()[0], (Vec3f{5, 6, 7}));
}

// `surrounded_for` waits for a streak of steps with 80% of the agents surrounding, counted
// from when the event was armed; the second event's streak starts after the first fired.
TEST(Events, SurroundedForWaitsForTheStreakAfterTheEventBefore) {
  Scenario s = Base(8);
  Event* first = s.add_events();
  first->set_surrounded_for(25);
  Set(first->mutable_position(), {12, 28, 20});
  Event* second = s.add_events();
  second->set_surrounded_for(25);
  Set(second->mutable_position(), {28, 12, 20});
  ValidateScenario(s, nullptr);
  World w(s, 2);
  std::vector<int> fired;
  int streak = 0;
  std::vector<int> streak_at_fire;
  StepUntil(&w, 1500, [&](const World& x) {
    if (x.events().scheduled > 0) {
      fired.push_back(x.step());
      streak_at_fire.push_back(streak);
    }
    streak = SurroundFraction(x) >= 0.8 ? streak + 1 : 0;
    return fired.size() == 2;
  });
  ASSERT_EQ(fired.size(), 2u) << "the swarm never surrounded long enough";
  // Each fired after 25 surrounding steps (the streak of the steps before the firing one).
  EXPECT_GE(streak_at_fire[0], 25);
  EXPECT_GE(streak_at_fire[1], 25);
  // The second needed the swarm to re-surround the relocated target first.
  EXPECT_GT(fired[1] - fired[0], 25);
  EXPECT_EQ(w.target_positions()[0], (Vec3f{28, 12, 20}));
}

// A target that starts inactive is tracked only once added, and the swarm splits over the
// two clusters (the central assignment at once; the decentralised one once the scattered
// agents have met, in 130 steps here); once it is removed, everyone tracks the first again
// at once.
TEST(Events, AddAndRemoveATarget) {
  for (const auto mode : {Islands::CENTRAL, Islands::DECENTRALISED}) {
    SCOPED_TRACE(Islands::Assignment_Name(mode));
    Scenario s = Base(10);
    s.mutable_islands()->set_assignment(mode);
    s.mutable_targets()->set_count(2);
    Target* t = s.mutable_targets()->add_placed();
    Set(t->mutable_position(), {20, 20, 38});
    t->set_inactive(true);
    Event* add = s.add_events();
    add->set_step(10);
    add->set_target(1);
    add->set_add_target(true);
    Event* remove = s.add_events();
    remove->set_step(400);
    remove->set_target(1);
    remove->set_remove_target(true);
    ValidateScenario(s, nullptr);
    World w(s, 1);
    auto on = [&](int target) {
      int n = 0;
      for (int x : w.agent_target()) n += x == target;
      return n;
    };
    EXPECT_EQ(w.num_clusters(), 1);
    EXPECT_EQ(on(0), 10);
    StepUntil(&w, 9, [](const World&) { return false; });
    EXPECT_EQ(on(0), 10);
    StepUntil(&w, 1, [](const World&) { return false; });  // step 10: added
    EXPECT_TRUE(w.target_active()[1]);
    EXPECT_EQ(w.num_clusters(), 2);
    const int split = StepUntil(&w, 389, [&](const World&) { return on(1) == 5; });
    if (mode == Islands::CENTRAL) {
      EXPECT_EQ(split, 1);
    }
    EXPECT_EQ(on(0), 5);
    EXPECT_EQ(on(1), 5);
    StepUntil(&w, 390 - split, [](const World&) { return false; });  // step 400: removed
    EXPECT_EQ(w.step(), 400);
    EXPECT_FALSE(w.target_active()[1]);
    EXPECT_EQ(w.num_clusters(), 1);
    EXPECT_EQ(on(0), 10);
  }
}

// A new motion starts where the target is; a new speed changes the current motion's pace.
TEST(Events, MotionAndSpeed) {
  Scenario s = Base(1);
  Event* go = s.add_events();
  go->set_step(10);
  go->mutable_motion()->set_pattern(Motion::WAYPOINTS);
  go->mutable_motion()->set_speed(1);
  Set(go->mutable_motion()->add_waypoints(), {20, 20, 39});
  Event* faster = s.add_events();
  faster->set_step(60);
  faster->set_speed(3);
  ValidateScenario(s, nullptr);
  World w(s, 1);
  StepUntil(&w, 10, [](const World&) { return false; });
  const float z10 = w.target_positions()[0].z;
  StepUntil(&w, 50, [](const World&) { return false; });
  const float z60 = w.target_positions()[0].z;
  StepUntil(&w, 50, [](const World&) { return false; });
  const float z110 = w.target_positions()[0].z;
  EXPECT_NEAR(z60 - z10, 50 * 0.02f * 1, 1e-3f);
  EXPECT_NEAR(z110 - z60, 50 * 0.02f * 3, 1e-3f);
  EXPECT_EQ(w.target_positions()[0].x, 20.0f);
}

// A wall added between an agent and the target blocks its ToF rays and the straight path
// (the geodesic distance grows); removed, both are back.
TEST(Events, AddAndRemoveAnObstacle) {
  Scenario s = Base(1);
  s.set_voxel_size(1);
  s.mutable_sensing()->set_tof_sensors(18);
  Obstacle* wall = s.add_obstacles();
  wall->set_shape(BOX);
  Set(wall->mutable_center(), {14, 20, 20});
  Set(wall->mutable_size(), {1, 24, 24});
  wall->set_inactive(true);
  Event* add = s.add_events();
  add->set_step(1);
  add->add_add_obstacles(0);
  Event* remove = s.add_events();
  remove->set_step(2);
  remove->add_remove_obstacles(0);
  ValidateScenario(s, nullptr);
  World w(s, 1);
  auto hold = [&] {
    w.SetAgentPosition(0, {10, 20, 20});
    std::vector<float> actions(3, 0.0f), obs(w.obs_size()), rewards(1);
    w.Step(actions, obs, rewards);
    w.SetAgentPosition(0, {10, 20, 20});
    w.Sense();
  };
  w.SetAgentPosition(0, {10, 20, 20});
  w.Sense();
  float max_tof = 0;
  for (float t : w.tof()) max_tof = std::max(max_tof, t);
  EXPECT_EQ(max_tof, 0.0f);
  EXPECT_NEAR(w.target_distance()[0], 10.0f, 1e-3f);
  EXPECT_FALSE(w.obstacles()[0].active);
  hold();  // step 1: the wall is in
  EXPECT_TRUE(w.obstacles()[0].active);
  max_tof = 0;
  for (float t : w.tof()) max_tof = std::max(max_tof, t);
  EXPECT_GT(max_tof, 0.3f);
  EXPECT_GT(w.target_distance()[0], 20.0f);  // round a 24-unit wall
  hold();                                    // step 2: gone again
  max_tof = 0;
  for (float t : w.tof()) max_tof = std::max(max_tof, t);
  EXPECT_EQ(max_tof, 0.0f);
  EXPECT_NEAR(w.target_distance()[0], 10.0f, 1e-3f);
}

using testing::Refusal;

TEST(Events, BadEventsAreRefusedNamingTheField) {
  Scenario s = Base(2);
  s.add_events()->set_target(3);
  EXPECT_NE(Refusal(s).find("events[0].target"), std::string::npos) << Refusal(s);
  s = Base(2);
  s.add_events()->set_remove_target(true);
  EXPECT_NE(Refusal(s).find("removes the last tracked target"), std::string::npos) << Refusal(s);
  s = Base(2);
  s.add_events()->add_add_obstacles(0);
  EXPECT_NE(Refusal(s).find("events[0].add_obstacles[0]"), std::string::npos) << Refusal(s);
  s = Base(2);
  s.add_events();
  s.add_events()->set_speed(-1);
  EXPECT_NE(Refusal(s).find("events[1].speed"), std::string::npos) << Refusal(s);
  // A relocation into an obstacle that is in the world at that moment.
  s = Base(2);
  Obstacle* box = s.add_obstacles();
  Set(box->mutable_center(), {10, 10, 10});
  Set(box->mutable_size(), {4, 4, 4});
  box->set_inactive(true);
  Set(s.add_events()->mutable_position(), {10, 10, 10});  // not in the world yet: fine
  EXPECT_EQ(Refusal(s), "");
  s.mutable_events(0)->add_add_obstacles(0);
  EXPECT_NE(Refusal(s).find("events[0].position: lies inside obstacles[0]"), std::string::npos)
      << Refusal(s);
  s = Base(2);
  Event* both = s.add_events();
  Set(both->mutable_position(), {5, 5, 5});
  both->set_random_position(true);
  EXPECT_NE(Refusal(s).find("events[0].random_position"), std::string::npos) << Refusal(s);
}

}  // namespace
}  // namespace swarm
