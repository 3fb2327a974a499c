// WorldBatch: contiguous observations for all worlds, resets at episode end, and a step
// loop that does not touch the heap.
#include "world/batch.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include "world/scenario.h"
#include "world/scripted.h"

namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace swarm {
namespace {

// Moving targets with the random tick, moving obstacles, three clusters' worth of targets:
// every code path of the step.
Scenario Busy(int episode_steps) {
  Scenario s;
  s.set_arena_size(30);
  s.set_episode_steps(episode_steps);
  s.mutable_agents()->set_count(12);
  RandomObstacles* r = s.mutable_random_obstacles();
  r->set_count(20);
  r->set_min_size(1);
  r->set_max_size(4);
  r->add_shapes(BOX);
  r->add_shapes(SPHERE);
  r->add_shapes(CYLINDER);
  r->set_moving_fraction(0.3f);
  r->mutable_motion()->set_pattern(Motion::OSCILLATE);
  Targets* t = s.mutable_targets();
  t->set_count(3);
  t->mutable_motion()->set_pattern(Motion::RANDOM_WAYPOINTS);
  t->mutable_motion()->set_speed(3);
  t->mutable_random_tick()->set_enabled(true);
  ValidateScenario(s, nullptr);
  return s;
}

void ScriptedBatchActions(WorldBatch& batch, std::vector<float>& actions) {
  const int n = batch.agents_per_world();
  for (int w = 0; w < batch.num_worlds(); ++w)
    ScriptedActions(batch.world(w), std::span<float>(actions).subspan(3 * n * w, 3 * n));
}

TEST(WorldBatch, ObservationsAreEachWorldsRowsInOrder) {
  WorldBatch batch(Busy(900), 3, 7);
  ASSERT_EQ(batch.total_agents(), 36);
  std::vector<float> actions(3 * batch.total_agents(), 0.3f), obs(12 * batch.obs_size());
  for (int i = 0; i < 5; ++i) batch.Step(actions);
  for (int w = 0; w < 3; ++w) {
    batch.world(w).Observe(obs);
    for (size_t k = 0; k < obs.size(); ++k)
      ASSERT_EQ(obs[k], batch.observations()[w * obs.size() + k]) << "world " << w;
  }
  // Worlds are seeded differently.
  EXPECT_NE(batch.world(0).agent_positions()[0], batch.world(1).agent_positions()[0]);
}

TEST(WorldBatch, ResetsAWorldWhenItsEpisodeEnds) {
  WorldBatch batch(Busy(20), 2, 1);
  std::vector<float> actions(3 * batch.total_agents(), 0.0f);
  for (int i = 0; i < 19; ++i) {
    batch.Step(actions);
    ASSERT_EQ(batch.dones()[0], 0);
  }
  batch.Step(actions);
  EXPECT_EQ(batch.dones()[0], 1);
  EXPECT_EQ(batch.dones()[1], 1);
  EXPECT_EQ(batch.world(0).step(), 0);
  batch.Step(actions);
  EXPECT_EQ(batch.dones()[0], 0);
  EXPECT_EQ(batch.world(0).step(), 1);
}

// The step observer sees every world after every step, an ending episode at its last step
// (before the reset), in world order.
TEST(WorldBatch, StepObserverSeesTheLastStepBeforeTheReset) {
  WorldBatch batch(Busy(20), 2, 1);
  std::vector<int> seen;  // w * 1000 + the world's step, negative when done
  batch.set_step_observer([&](int w, const World& world, bool done) {
    EXPECT_EQ(&world, &batch.world(w));
    seen.push_back((done ? -1 : 1) * (w * 1000 + world.step()));
  });
  std::vector<float> actions(3 * batch.total_agents(), 0.0f);
  for (int i = 0; i < 21; ++i) batch.Step(actions);
  ASSERT_EQ(seen.size(), 42u);
  EXPECT_EQ(seen[0], 1);
  EXPECT_EQ(seen[1], 1001);
  EXPECT_EQ(seen[38], -20);
  EXPECT_EQ(seen[39], -1020);
  EXPECT_EQ(seen[40], 1);  // the new episode's first step
  EXPECT_EQ(batch.world(0).step(), 1);
}

// The paths the forces and the islands add: gravity, drag, wind with gusts, a target that
// is never tracked (Target.inactive), and either island assignment.
Scenario Windy(Islands::Assignment assignment) {
  Scenario s = Busy(100000);
  s.mutable_physics()->set_gravity(9.81f);
  s.mutable_physics()->set_linear_drag(0.37f);
  s.mutable_physics()->mutable_wind()->mutable_mean()->set_x(1);
  s.mutable_physics()->mutable_wind()->set_gust_std(0.5f);
  s.mutable_targets()->set_count(4);
  for (int i = 0; i < 4; ++i) s.mutable_targets()->add_placed()->set_inactive(i == 3);
  s.mutable_islands()->set_assignment(assignment);
  ValidateScenario(s, nullptr);
  return s;
}

// A training mixture: each world flies one member at a time and draws the next at its
// reset; every member is flown, each as its own merged scenario (here a 30- and a 50-unit
// arena); the same seed gives the same members and worlds.
TEST(WorldBatch, MixtureWorldsDrawTheirMemberAtEachReset) {
  Scenario s = Busy(10);
  s.add_mixture();  // the scenario as it is
  s.add_mixture()->set_arena_size(50);
  ValidateScenario(s, nullptr);
  auto run = [&s](std::vector<int>* members, std::vector<float>* arenas) {
    WorldBatch batch(s, 3, 5);
    std::vector<float> actions(3 * batch.total_agents(), 0.2f);
    for (int i = 0; i < 400; ++i) {
      batch.Step(actions);
      for (int w = 0; w < batch.num_worlds(); ++w)
        if (batch.dones()[w]) {
          members->push_back(batch.member(w));
          arenas->push_back(batch.world(w).scenario().arena_size());
          EXPECT_EQ(batch.world(w).step(), 0);
          EXPECT_EQ(batch.world(w).num_agents(), 12);
        }
    }
    for (float x : batch.observations()) ASSERT_TRUE(std::isfinite(x));
  };
  std::vector<int> members, again;
  std::vector<float> arenas, arenas_again;
  run(&members, &arenas);
  ASSERT_EQ(members.size(), 120u);  // 3 worlds x 40 episodes
  const long second = std::count(members.begin(), members.end(), 1);
  EXPECT_GT(second, 30);
  EXPECT_LT(second, 90);
  for (size_t i = 0; i < members.size(); ++i) EXPECT_EQ(arenas[i], members[i] ? 50 : 30);
  run(&again, &arenas_again);
  EXPECT_EQ(members, again);
  // A world that comes back to a member flies its copy of it again.
  WorldBatch batch(s, 1, 5);
  std::vector<float> actions(3 * batch.total_agents(), 0.0f);
  const World* first[2] = {nullptr, nullptr};
  int returns = 0;
  for (int i = 0; i < 200; ++i) {
    batch.Step(actions);
    const World*& seen = first[batch.member(0)];
    if (seen == nullptr) seen = &batch.world(0);
    returns += seen == &batch.world(0) && batch.dones()[0];
    EXPECT_EQ(seen, &batch.world(0));
  }
  EXPECT_GT(returns, 10);
}

// A mixture with stages: the worlds fly the first stage's member until the progress passes
// its end, and from their next reset only the second's.
TEST(WorldBatch, MixtureStagesFollowTheRunsProgress) {
  Scenario s = Busy(10);
  s.add_mixture()->set_until_progress(0.5f);
  Scenario* late = s.add_mixture();
  late->set_arena_size(50);
  late->set_from_progress(0.5f);
  ValidateScenario(s, nullptr);
  WorldBatch batch(s, 3, 5);
  std::vector<float> actions(3 * batch.total_agents(), 0.2f);
  auto episodes = [&](int steps) {
    std::vector<int> members;
    for (int i = 0; i < steps; ++i) {
      batch.Step(actions);
      for (int w = 0; w < batch.num_worlds(); ++w)
        if (batch.dones()[w]) members.push_back(batch.member(w));
    }
    return members;
  };
  for (int w = 0; w < 3; ++w) EXPECT_EQ(batch.member(w), 0);
  batch.SetProgress(0.4f);
  const std::vector<int> early = episodes(100);
  ASSERT_EQ(early.size(), 30u);  // 10-step episodes
  EXPECT_EQ(std::count(early.begin(), early.end(), 0), 30);
  batch.SetProgress(0.5f);
  const std::vector<int> later = episodes(100);
  ASSERT_EQ(later.size(), 30u);
  EXPECT_EQ(std::count(later.begin(), later.end(), 1), 30);
  for (int w = 0; w < 3; ++w) EXPECT_EQ(batch.world(w).scenario().arena_size(), 50);
  batch.SetProgress(1.0f);  // the end of the run is the last stage's
  const std::vector<int> end = episodes(20);
  EXPECT_EQ(std::count(end.begin(), end.end(), 1), static_cast<long>(end.size()));
  // An actor that joins late: its worlds, not stepped yet, start in the late stage at once.
  WorldBatch joined(s, 3, 6);
  joined.SetProgress(0.8f);
  for (int w = 0; w < 3; ++w) {
    EXPECT_EQ(joined.member(w), 1);
    EXPECT_EQ(joined.world(w).scenario().arena_size(), 50);
  }
  for (float x : joined.observations()) ASSERT_TRUE(std::isfinite(x));
}

TEST(WorldBatch, StepLoopDoesNotAllocate) {
  for (const Scenario& scenario :
       {Busy(100000), Windy(Islands::DECENTRALISED), Windy(Islands::CENTRAL)}) {
    SCOPED_TRACE(Islands::Assignment_Name(scenario.islands().assignment()));
    WorldBatch batch(scenario, 2, 3);
    std::vector<float> actions(3 * batch.total_agents());
    for (int i = 0; i < 300; ++i) {  // warm-up: buffers reach their working size
      ScriptedBatchActions(batch, actions);
      batch.Step(actions);
    }
    allocations = 0;
    counting = true;
    for (int i = 0; i < 600; ++i) {
      ScriptedBatchActions(batch, actions);
      batch.Step(actions);
    }
    counting = false;
    EXPECT_EQ(allocations.load(), 0);
    for (float r : batch.rewards()) ASSERT_TRUE(std::isfinite(r));
  }
}

}  // namespace
}  // namespace swarm
