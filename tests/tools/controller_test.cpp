// Tests for tools/controller.h: which block of the observation a checkpoint and a scenario
// disagree on, a controller refusing a world it cannot observe, and PlayEpisode flying as a
// hand-written loop does.
#include "tools/controller.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "learner/trainer.h"
#include "world/scenario.h"
#include "world/scripted.h"

namespace swarm {
namespace {

// A small world: 5 drones, one placed target, 60 steps.
Scenario Small(int tof, int bins, int neighbours) {
  Scenario s;
  s.set_name("small");
  s.set_arena_size(20);
  s.set_episode_steps(60);
  s.mutable_agents()->set_count(5);
  s.mutable_sensing()->set_tof_sensors(tof);
  s.mutable_sensing()->set_histogram_bins(bins);
  s.mutable_sensing()->set_nearest_neighbours(neighbours);
  s.mutable_targets()->set_count(1);
  auto* p = s.mutable_targets()->add_placed()->mutable_position();
  p->set_x(10), p->set_y(10), p->set_z(10);
  ValidateScenario(s, nullptr);
  return s;
}

// An untrained PPO policy for `scenario`'s observations, as a checkpoint of it would hold.
CheckpointPolicy UntrainedPolicy(const Scenario& scenario) {
  CheckpointPolicy p;
  p.path = "ck.pb";
  p.config.mutable_network()->add_hidden(16);
  p.scenario = scenario;
  p.snapshot = MakeTrainer(p.config, ObservationSize(scenario), kActionSize, 3)->Snapshot();
  return p;
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(ObservationMismatchTest, NamesEveryBlockThatDiffersAndNoOther) {
  const CheckpointPolicy policy = UntrainedPolicy(Small(18, 32, 0));
  EXPECT_EQ(ObservationMismatch(policy, Small(18, 32, 0)), "");

  Scenario tof = Small(12, 32, 0);
  tof.set_name("table2_arena10_4static");
  const std::string t = ObservationMismatch(policy, tof);
  EXPECT_PRED2(Contains, t,
               "checkpoint ck.pb expects 18 ToF readings (tof block width 18), scenario "
               "table2_arena10_4static gives 12 (tof block width 12)");
  EXPECT_FALSE(Contains(t, "hvc")) << t;
  EXPECT_FALSE(Contains(t, "neighbours")) << t;

  const std::string hn = ObservationMismatch(policy, Small(18, 8, 2));
  EXPECT_PRED2(Contains, hn, "expects 32 HVC bins per axis (hvc block width 96)");
  EXPECT_PRED2(Contains, hn, "gives 8 (hvc block width 24)");
  EXPECT_PRED2(Contains, hn, "expects 0 nearest-neighbour offsets (neighbours block width 0)");
  EXPECT_PRED2(Contains, hn, "gives 2 (neighbours block width 6)");
  EXPECT_FALSE(Contains(hn, "ToF")) << hn;
}

TEST(ControllerTest, RefusesAWorldItsPolicyCannotObserve) {
  const CheckpointPolicy policy = UntrainedPolicy(Small(0, 4, 0));
  const World world(Small(6, 4, 0), 1);
  try {
    Controller c(&policy, world);
    ADD_FAILURE() << "a policy for 0 ToF readings accepted a world with 6";
  } catch (const std::runtime_error& e) {
    EXPECT_PRED2(Contains, e.what(), "tof block width 6");
  }
  const World fits(Small(0, 4, 0), 1);
  EXPECT_NO_THROW(Controller(&policy, fits));
  EXPECT_NO_THROW(Controller(nullptr, world));  // scripted flies anything
}

// The scripted controller through PlayEpisode flies exactly as a loop of ScriptedActions.
TEST(PlayEpisodeTest, ScriptedIsTheHandWrittenLoop) {
  const Scenario s = Small(6, 4, 0);
  World by_hand(s, 7);
  const int n = by_hand.num_agents();
  std::vector<float> actions(3 * n), obs(static_cast<size_t>(n) * by_hand.obs_size()), rewards(n);
  EpisodeMetrics m;
  m.Begin(by_hand, 0);
  for (bool done = false; !done;) {
    ScriptedActions(by_hand, actions);
    done = by_hand.Step(actions, obs, rewards);
    m.Record(by_hand);
  }
  World world(s, 7);
  Controller scripted(nullptr, world);
  int steps = 0;
  const EpisodeResult r = PlayEpisode(&world, &scripted, 0, [&](const World&) { ++steps; });
  EXPECT_EQ(steps, 60);
  EXPECT_EQ(r.ToJson(), m.Finish(by_hand).ToJson());
  for (int a = 0; a < n; ++a) {
    EXPECT_EQ(world.agent_positions()[a].x, by_hand.agent_positions()[a].x) << a;
    EXPECT_EQ(world.agent_positions()[a].y, by_hand.agent_positions()[a].y) << a;
  }
}

// A policy flies the same episode twice from the same seed (deterministic actions).
TEST(PlayEpisodeTest, PolicyEpisodesRepeat) {
  const Scenario s = Small(0, 4, 1);
  const CheckpointPolicy policy = UntrainedPolicy(s);
  std::string first;
  for (int i = 0; i < 2; ++i) {
    World world(s, 3);
    Controller c(&policy, world);
    const std::string json = PlayEpisode(&world, &c, 0).ToJson();
    if (i == 0) first = json;
    EXPECT_EQ(json, first);
  }
}

}  // namespace
}  // namespace swarm
