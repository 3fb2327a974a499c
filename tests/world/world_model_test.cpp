// Tests for world/world_model.h: the observation layout tiles the observation for every
// shipped scenario, agrees with ObservationSize() and with what World::Observe writes, and
// the derived constants follow the scenario.
#include "world/world_model.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "world/scenario.h"
#include "world/world.h"

namespace swarm {
namespace {

// The blocks, in order, cover [0, size) with neither gap nor overlap.
void ExpectTiles(const ObservationLayout& layout) {
  int end = 0;
  for (const ObservationBlock& b : layout.blocks()) {
    EXPECT_EQ(b.offset, end);
    EXPECT_GE(b.width, 0);
    end = b.end();
  }
  EXPECT_EQ(end, layout.size);
}

TEST(ObservationLayoutTest, TilesEveryShippedScenario) {
  int files = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(SWARM_SOURCE_DIR) + "/scenarios")) {
    if (entry.path().extension() != ".pbtxt") continue;
    const std::string path = entry.path().string();
    SCOPED_TRACE(path);
    ++files;
    const Scenario s = LoadScenario(path);
    const ObservationLayout layout(s);
    ExpectTiles(layout);
    EXPECT_EQ(layout.size, ObservationSize(s));
    EXPECT_EQ(layout.hvc.width, 3 * s.sensing().histogram_bins());
    EXPECT_EQ(layout.tof.width, s.sensing().tof_sensors());
    EXPECT_EQ(layout.neighbours.width, 3 * s.sensing().nearest_neighbours());
  }
  EXPECT_GE(files, 5);
}

TEST(ObservationLayoutTest, PaperDefaultsGive121) {
  Scenario s;
  s.mutable_sensing()->set_nearest_neighbours(0);
  const ObservationLayout layout(s);
  EXPECT_EQ(layout.direction.offset, 0);
  EXPECT_EQ(layout.direction.width, 3);
  EXPECT_EQ(layout.distance.offset, 3);
  EXPECT_EQ(layout.hvc.offset, 4);
  EXPECT_EQ(layout.tof.offset, 4 + 3 * 32);
  EXPECT_EQ(layout.velocity.offset, 4 + 3 * 32 + 18);
  EXPECT_EQ(layout.size, 121);
}

TEST(ObservationLayoutTest, TilesWithEmptyBlocks) {
  Scenario s;
  s.mutable_sensing()->set_tof_sensors(0);
  s.mutable_sensing()->set_nearest_neighbours(3);
  const ObservationLayout layout(s);
  ExpectTiles(layout);
  EXPECT_EQ(layout.tof.width, 0);
  EXPECT_EQ(layout.neighbours.width, 9);
}

// Observe fills exactly layout.size floats per agent: every one of them, none past the end,
// and each block holds what the world's accessors say.
TEST(ObservationLayoutTest, ObserveWritesExactlyTheLayout) {
  for (const char* name : {"learn_formation", "exp1b_obstacles", "exp5a_multi_target"}) {
    SCOPED_TRACE(name);
    Scenario s = LoadScenario(std::string(SWARM_SOURCE_DIR) + "/scenarios/" + name + ".pbtxt");
    s.mutable_sensing()->set_nearest_neighbours(2);
    const World w(s, 5);
    const ObservationLayout& layout = w.model().observation;
    ASSERT_EQ(w.obs_size(), layout.size);
    const int n = w.num_agents();
    const size_t used = static_cast<size_t>(n) * layout.size;
    const uint32_t sentinel = 0x7fc0beefu;  // a NaN that no sensor produces
    std::vector<float> obs(used + 16, std::bit_cast<float>(sentinel));
    w.Observe(std::span<float>(obs).first(used));
    for (size_t i = 0; i < used; ++i)
      ASSERT_NE(std::bit_cast<uint32_t>(obs[i]), sentinel) << "float " << i << " not written";
    for (size_t i = used; i < obs.size(); ++i)
      ASSERT_EQ(std::bit_cast<uint32_t>(obs[i]), sentinel) << "float " << i << " written";
    for (int a = 0; a < n; ++a) {
      const float* o = &obs[static_cast<size_t>(a) * layout.size];
      EXPECT_EQ(o[layout.direction.offset + 2], w.target_direction()[a].z);
      for (int j = 0; j < layout.tof.width; ++j)
        EXPECT_EQ(o[layout.tof.offset + j], w.tof()[static_cast<size_t>(a) * layout.tof.width + j]);
      EXPECT_EQ(o[layout.velocity.offset], 0.0f);  // agents spawn at rest
    }
  }
}

TEST(WorldModelTest, DerivedConstantsFollowTheScenario) {
  Scenario s;
  s.set_arena_size(40);
  s.mutable_agents()->set_count(7);
  s.mutable_targets()->set_count(3);
  s.mutable_sensing()->set_tof_sensors(12);
  Box* box = s.mutable_targets()->mutable_spawn_box();
  box->mutable_min()->set_x(1), box->mutable_min()->set_y(2), box->mutable_min()->set_z(3);
  box->mutable_max()->set_x(4), box->mutable_max()->set_y(5), box->mutable_max()->set_z(6);
  const WorldModel m(s);
  EXPECT_EQ(m.num_agents, 7);
  EXPECT_EQ(m.num_targets, 3);
  EXPECT_EQ(m.tof_count, 12);
  EXPECT_EQ(m.tof_directions.size(), 12u);
  EXPECT_EQ(m.arena, 40.0f);
  EXPECT_EQ(m.dc, s.sensing().comm_radius());
  EXPECT_EQ(m.ds, s.sensing().safe_distance());
  EXPECT_EQ(m.spawn_lo, (Vec3f{0, 0, 0}));  // no agents.spawn_box: the arena
  EXPECT_EQ(m.spawn_hi, (Vec3f{40, 40, 40}));
  EXPECT_EQ(m.target_lo, (Vec3f{1, 2, 3}));
  EXPECT_EQ(m.target_hi, (Vec3f{4, 5, 6}));
  EXPECT_EQ(m.voxel, EffectiveVoxelSize(s));
  EXPECT_EQ(m.cost_voxel, 2 * EffectiveVoxelSize(s));
  EXPECT_EQ(m.observation.size, ObservationSize(s));
}

}  // namespace
}  // namespace swarm
