// Tests for world/world_state.h: the state and the scratch are sized once from the model,
// and the state's generator is seeded from the world's seed.
#include "world/world_state.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <type_traits>

namespace swarm {
namespace {

Scenario Small(int agents, int targets) {
  Scenario s;
  s.set_arena_size(20);
  s.mutable_agents()->set_count(agents);
  s.mutable_targets()->set_count(targets);
  s.mutable_sensing()->set_tof_sensors(6);
  return s;
}

static_assert(!std::is_copy_constructible_v<WorldState>, "fields point into the grids");

TEST(WorldStateTest, SizedFromTheModel) {
  const WorldModel m(Small(5, 3));
  const WorldState st(m, 1);
  EXPECT_EQ(st.step, 0);
  EXPECT_EQ(st.agent_pos.size(), 5u);
  EXPECT_EQ(st.agent_vel.size(), 5u);
  EXPECT_EQ(st.target_pos.size(), 3u);
  EXPECT_EQ(st.tof.size(), 5u * 6);
  EXPECT_EQ(st.nav_fields.size(), 3u);
  EXPECT_EQ(st.terms.penalty.size(), 5u);
  EXPECT_EQ(st.grid.voxel(), m.voxel);
  EXPECT_EQ(st.cost_grid.voxel(), m.cost_voxel);
  EXPECT_TRUE(std::all_of(st.prev_target_cluster.begin(), st.prev_target_cluster.end(),
                          [](int c) { return c == -1; }));
  const WorldScratch scratch(m);
  EXPECT_EQ(scratch.marks.size(), 5u);  // max(agents, targets)
  EXPECT_EQ(scratch.cost.size(), 25u);
  EXPECT_EQ(scratch.quota.size(), 3u);
  EXPECT_EQ(WorldScratch(WorldModel(Small(2, 4))).marks.size(), 4u);
}

TEST(WorldStateTest, RngFollowsTheSeed) {
  const WorldModel m(Small(2, 1));
  WorldState a(m, 7), b(m, 7), c(m, 8);
  const uint64_t x = a.rng.Next();
  EXPECT_EQ(x, b.rng.Next());
  EXPECT_NE(x, c.rng.Next());
}

}  // namespace
}  // namespace swarm
