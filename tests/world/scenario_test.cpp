// Tests for world/scenario.h: a bad scenario file fails at load with file, line, field and
// reason, both through LoadScenario and through the swarm_sim binary.
#include "world/scenario.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/run_command.h"

namespace swarm {
namespace {

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

class ScenarioFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           (std::string("scenario_test_") + info->name() + "_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }

  // what() of the ConfigError LoadScenario throws for `text`.
  std::string LoadError(const std::string& name, const std::string& text) {
    const std::string path = Write(name, text);
    try {
      LoadScenario(path);
    } catch (const ConfigError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no ConfigError for " << name << ":\n" << text;
    return "";
  }

  std::filesystem::path dir_;
};

// A bad file, the line its error must point at, the field path and a word of the reason.
struct BadFile {
  const char* name;
  const char* text;
  int line;
  const char* field;
  const char* reason;
};

const BadFile kBadFiles[] = {
    {"unknown_field.pbtxt",
     "arena_size: 10\n"
     "agents {\n"
     "  count: 3\n"
     "  radios: 0.5\n"  // line 4
     "}\n",
     4, "radios", "no field named"},
    {"negative_radius.pbtxt",
     "arena_size: 10\n"
     "agents {\n"
     "  count: 3\n"
     "  radius: -0.5\n"  // line 4
     "}\n",
     4, "agents.radius", "must be > 0"},
    {"negative_closing_weight.pbtxt",
     "arena_size: 10\n"
     "rewards { closing_weight: -1 }\n",
     2, "rewards.closing_weight", "must be in [0, 100]"},
    {"zero_closing_horizon.pbtxt",
     "arena_size: 10\n"
     "rewards {\n"
     "  closing_weight: 1\n"
     "  closing_horizon: 0\n"  // line 4
     "}\n",
     4, "rewards.closing_horizon", "must be > 0"},
    // Infinity is refused as NaN is, in every float field: these three crashed swarm_sim in
    // the voxel grid, and a NaN reward weight wrote metrics that were not JSON.
    {"infinite_arena.pbtxt",
     "name: \"inf\"\n"
     "arena_size: inf\n",  // line 2
     2, "arena_size", "must be finite (got inf)"},
    {"infinite_gravity.pbtxt",
     "arena_size: 10\n"
     "physics { gravity: inf }\n",
     2, "physics.gravity", "must be finite (got inf)"},
    {"infinite_max_speed.pbtxt",
     "arena_size: 10\n"
     "agents {\n"
     "  max_speed: infinity\n"  // line 3
     "}\n",
     3, "agents.max_speed", "must be finite (got inf)"},
    {"huge_episode.pbtxt",
     "arena_size: 10\n"
     "episode_steps: 2000000000\n",
     2, "episode_steps", "must be in [1, 1e+06]"},
    // Counts and periods have upper bounds: each of these hung swarm_sim (or crashed it, the
    // period at 2^30).
    {"many_random_obstacles.pbtxt",
     "arena_size: 50\n"
     "random_obstacles { count: 100000 }\n",
     2, "random_obstacles.count", "must be in [0, 1000]"},
    {"many_random_walls.pbtxt",
     "arena_size: 50\n"
     "random_walls {\n"
     "  count: 5000\n"  // line 3
     "  min_position: 10 max_position: 20\n"
     "}\n",
     3, "random_walls.count", "must be in [0, 200]"},
    {"long_reassign_period.pbtxt",
     "arena_size: 50\n"
     "islands { reassign_period: 1073741824 }\n",
     2, "islands.reassign_period", "must be in [1, 10000]"},
    {"huge_arena.pbtxt", "arena_size: 1e20\n", 1, "arena_size", "must be in [0.001, 10000]"},
    {"central_crowd.pbtxt",
     "arena_size: 1000\n"
     "agents { count: 1024 }\n"
     "islands { assignment: CENTRAL }\n",
     2, "agents.count", "the central assignment handles at most 512"},
    {"nan_reward_weight.pbtxt",
     "arena_size: 10\n"
     "rewards { navigation_weight: nan }\n",
     2, "rewards.navigation_weight", "must be finite (got nan)"},
    {"nan_second_obstacle.pbtxt",
     "arena_size: 10\n"
     "obstacles { center { x: 5 y: 5 z: 5 } size { x: 1 y: 1 z: 1 } }\n"
     "obstacles {\n"
     "  center { x: 5 y: -nan z: 5 }\n"  // line 4
     "  size { x: 1 y: 1 z: 1 }\n"
     "}\n",
     4, "obstacles[1].center.y", "must be finite (got"},
    {"zero_size.pbtxt",
     "arena_size: 10\n"
     "obstacles {\n"
     "  center { x: 5 y: 5 z: 5 }\n"
     "  size { x: 0 y: 1 z: 1 }\n"  // line 4
     "}\n",
     4, "obstacles[0].size.x", "must be > 0"},
    // 500 drones of radius 0.5 need 500 * 1^3 units^3; the 7-unit arena has 343.
    {"too_many_agents.pbtxt",
     "name: \"crowded\"\n"
     "arena_size: 7\n"
     "agents {\n"
     "  radius: 0.5\n"
     "  count: 500\n"  // line 5
     "}\n"
     "islands { assignment: CENTRAL }\n",
     5, "agents.count", "free space"},
    // The decentralised island assignment takes at most 256 agents.
    {"too_many_for_decentralised.pbtxt",
     "name: \"big\"\n"
     "agents {\n"
     "  count: 300\n"  // line 3
     "}\n",
     3, "agents.count", "set islands { assignment: CENTRAL }"},
    // Box [8, 12]^3; the target at (10, 11, 10) is inside it.
    {"target_in_obstacle.pbtxt",
     "arena_size: 20\n"
     "obstacles { center { x: 10 y: 10 z: 10 } size { x: 4 y: 4 z: 4 } }\n"
     "targets {\n"
     "  count: 1\n"
     "  placed { position { x: 10 y: 11 z: 10 } }\n"  // line 5
     "}\n",
     5, "targets.placed[0].position", "inside obstacles[0]"},
    {"training_observes_other.pbtxt",
     "arena_size: 20\n"
     "training {\n"
     "  sensing { histogram_bins: 4 }\n"
     "}\n",
     2, "training", "the hvc block is 96 floats wide, 12 as trained"},
    {"training_moves_a_block.pbtxt",  // the same size, the ToF block where offsets were
     "arena_size: 20\n"
     "sensing { nearest_neighbours: 1 }\n"
     "training { sensing { tof_sensors: 21 nearest_neighbours: 0 } }\n",
     3, "training", "the tof block is 18 floats wide, 21 as trained"},
    {"training_invalid.pbtxt",
     "arena_size: 20\n"
     "training { agents { spawn_box { min { x: 5 } max { x: 30 } } } }\n",
     2, "training", "agents.spawn_box.max.x"},
    {"wall_hole_too_small.pbtxt",
     "arena_size: 20\n"
     "random_walls {\n"
     "  count: 1 min_position: 10 max_position: 10\n"
     "  min_opening: 0.8 max_opening: 2\n"  // line 4
     "}\n",
     4, "random_walls.min_opening", "must exceed a drone's diameter (1)"},
    {"wall_without_position.pbtxt",
     "arena_size: 20\n"
     "random_walls { count: 2 max_position: 10 }\n",
     2, "random_walls.min_position", "is required"},
    {"wall_positions_reversed.pbtxt",
     "arena_size: 20\n"
     "random_walls { count: 1 min_position: 12 max_position: 8 }\n",
     2, "random_walls.max_position", "must be >= random_walls.min_position (12)"},
    {"mixture_changes_agents.pbtxt",
     "arena_size: 20\n"
     "agents { count: 6 }\n"
     "mixture { arena_size: 30 }\n"
     "mixture { agents { count: 8 } }\n",  // line 4
     4, "mixture[1].agents.count", "must keep the 6 agents"},
    {"mixture_changes_layout.pbtxt",
     "arena_size: 20\n"
     "mixture { sensing { histogram_bins: 4 } }\n",
     2, "mixture[0]", "the hvc block is 96 floats wide, 12 as trained"},
    {"mixture_invalid.pbtxt",
     "arena_size: 20\n"
     "mixture { random_walls { count: 1 } }\n",
     2, "mixture[0]", "random_walls.min_position"},
    {"mixture_with_overlay.pbtxt",
     "arena_size: 20\n"
     "mixture { training { arena_size: 30 } }\n",
     2, "mixture[0]", "holds no training overlay or mixture"},
    {"mixture_stage_gap.pbtxt",
     "arena_size: 20\n"
     "mixture { until_progress: 0.5 }\n"
     "mixture { from_progress: 0.6 }\n",
     2, "mixture[0].until_progress", "no member is drawn from progress 0.5 on"},
    {"mixture_stage_reversed.pbtxt",
     "arena_size: 20\n"
     "mixture { }\n"
     "mixture { from_progress: 0.6 until_progress: 0.4 }\n",
     3, "mixture[1].until_progress", "must be above from_progress (0.6)"},
    {"stage_outside_mixture.pbtxt",
     "arena_size: 20\n"
     "from_progress: 0.5\n",
     2, "from_progress", "only a mixture member has a stage"},
    {"mixture_in_overlay.pbtxt",
     "arena_size: 20\n"
     "training { mixture { arena_size: 30 } }\n",
     2, "training.mixture", "give the mixture in the scenario"},
    {"comm_radius.pbtxt",
     "arena_size: 20\n"
     "sensing {\n"
     "  safe_distance: 3\n"
     "  comm_radius: 3\n"  // line 4
     "}\n",
     4, "sensing.comm_radius", "must exceed"},
};

TEST_F(ScenarioFileTest, BadFilesFailWithFileLineFieldAndReason) {
  for (const BadFile& bad : kBadFiles) {
    SCOPED_TRACE(bad.name);
    const std::string what = LoadError(bad.name, bad.text);
    const std::string path = (dir_ / bad.name).string();
    // "FILE:LINE:" then the field and the reason.
    EXPECT_PRED2(Contains, what, path + ":" + std::to_string(bad.line) + ":");
    EXPECT_PRED2(Contains, what, bad.field);
    EXPECT_PRED2(Contains, what, bad.reason);
  }
}

TEST_F(ScenarioFileTest, FieldErrorsReadFileLinePathReason) {
  // The validation errors follow "FILE:LINE: PATH: REASON" exactly up to the reason.
  const std::string what = LoadError("r.pbtxt", kBadFiles[1].text);
  EXPECT_EQ(what.rfind((dir_ / "r.pbtxt").string() + ":4: agents.radius: must be > 0", 0), 0u)
      << what;
}

TEST_F(ScenarioFileTest, GoodFileLoadsWithDefaults) {
  const std::string path =
      Write("good.pbtxt",
            "name: \"good\"\n"
            "arena_size: 20\n"
            "agents { count: 5 }\n"
            "obstacles { center { x: 10 y: 10 z: 10 } size { x: 2 y: 2 z: 2 } }\n"
            "targets { count: 2 placed { position { x: 3 y: 3 z: 3 } } }\n");
  const Scenario s = LoadScenario(path);
  EXPECT_EQ(s.name(), "good");
  EXPECT_EQ(s.agents().count(), 5);
  EXPECT_FLOAT_EQ(s.agents().radius(), 0.5f);        // default
  EXPECT_FLOAT_EQ(s.sensing().comm_radius(), 9.0f);  // Table 4
  EXPECT_EQ(s.sensing().histogram_bins(), 32);       // Table 4
  EXPECT_EQ(s.targets().placed_size(), 1);
  EXPECT_FLOAT_EQ(EffectiveVoxelSize(s), 0.4f);            // 20 / 50
  EXPECT_EQ(ObservationSize(s), 3 + 1 + 3 * 32 + 18 + 3);  // 121
}

TEST_F(ScenarioFileTest, MissingFileNamesIt) {
  const std::string path = (dir_ / "nope.pbtxt").string();
  try {
    LoadScenario(path);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_PRED2(Contains, std::string(e.what()), path);
  }
}

TEST(ValidateScenarioTest, WithoutFileNamesFieldAndReason) {
  Scenario s;
  s.mutable_agents()->set_radius(-1);
  try {
    ValidateScenario(s, nullptr);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "scenario: agents.radius: must be > 0 and finite (got -1)");
  }
  Scenario ok;
  EXPECT_NO_THROW(ValidateScenario(ok, nullptr));
  // More placed targets than targets.count.
  Scenario placed;
  placed.mutable_targets()->set_count(1);
  placed.mutable_targets()->add_placed();
  placed.mutable_targets()->add_placed();
  EXPECT_THROW(ValidateScenario(placed, nullptr), ConfigError);
}

// The training overlay replaces the fields it gives (repeated ones are appended) and leaves
// no overlay behind; the scenario itself is untouched.
TEST(TrainingScenarioTest, MergesTheOverlay) {
  Scenario s;
  s.set_arena_size(50);
  Box* box = s.mutable_agents()->mutable_spawn_box();
  box->mutable_min()->set_x(3), box->mutable_max()->set_x(12);
  box->mutable_max()->set_y(45), box->mutable_max()->set_z(45);
  s.add_obstacles()->mutable_size()->set_x(1);
  Scenario& t = *s.mutable_training();
  t.mutable_agents()->mutable_spawn_box()->mutable_min()->set_x(0);
  t.mutable_agents()->mutable_spawn_box()->mutable_max()->set_x(50);
  t.add_obstacles()->mutable_size()->set_x(2);
  const Scenario trained = TrainingScenario(s);
  EXPECT_FALSE(trained.has_training());
  EXPECT_EQ(trained.agents().spawn_box().min().x(), 0);
  EXPECT_EQ(trained.agents().spawn_box().max().x(), 50);
  EXPECT_EQ(trained.agents().spawn_box().max().y(), 45);  // not in the overlay: kept
  ASSERT_EQ(trained.obstacles_size(), 2);
  EXPECT_EQ(trained.obstacles(1).size().x(), 2);
  EXPECT_EQ(s.agents().spawn_box().min().x(), 3);
  // No overlay: the scenario as it is.
  Scenario plain = s;
  plain.clear_training();
  EXPECT_EQ(TrainingScenario(plain).SerializeAsString(), plain.SerializeAsString());
}

// A wall with an opening is the strips around it, which cover the cross-section but for the
// opening; an opening as wide as the arena leaves a gap at the side (Experiment 3's wall).
TEST(WallWithOpeningTest, StripsCoverAllButTheOpening) {
  const std::vector<BoxSpec> hole = WallWithOpening(15, 1, 30, 14, 16, 10, 13);
  ASSERT_EQ(hole.size(), 4u);
  float area = 0;
  for (const BoxSpec& b : hole) {
    EXPECT_EQ(b.center.x, 15);
    EXPECT_EQ(b.size.x, 1);
    area += b.size.y * b.size.z;
    // No strip reaches into the opening.
    const bool apart = b.center.y + b.size.y / 2 <= 14 || b.center.y - b.size.y / 2 >= 16 ||
                       b.center.z + b.size.z / 2 <= 10 || b.center.z - b.size.z / 2 >= 13;
    EXPECT_TRUE(apart) << b.center.y << " " << b.center.z;
  }
  EXPECT_FLOAT_EQ(area, 30 * 30 - 2 * 3);
  const std::vector<BoxSpec> gap = WallWithOpening(25, 1, 50, 40, 50, 0, 50);
  ASSERT_EQ(gap.size(), 1u);
  EXPECT_FLOAT_EQ(gap[0].center.y, 20);
  EXPECT_FLOAT_EQ(gap[0].size.y, 40);
  EXPECT_FLOAT_EQ(gap[0].size.z, 50);
}

// Drawn walls keep to their ranges, their openings inside the arena, and differ from draw to
// draw; a range of one value gives one wall.
TEST(DrawWallsTest, OpeningsInRangeAndInsideTheArena) {
  Scenario s;
  s.set_arena_size(30);
  RandomWalls& w = *s.mutable_random_walls();
  w.set_count(2), w.set_min_position(10), w.set_max_position(20);
  w.set_min_opening(2), w.set_max_opening(8), w.set_square_opening(false);
  w.set_min_opening_center(0), w.set_max_opening_center(30);
  ValidateScenario(s, nullptr);
  Rng rng(7);
  std::vector<float> xs;
  for (int draw = 0; draw < 50; ++draw) {
    const std::vector<BoxSpec> boxes = DrawWalls(s, &rng);
    ASSERT_GE(boxes.size(), 4u);  // an opening at an edge drops a strip
    for (const BoxSpec& b : boxes) {
      EXPECT_GE(b.center.x, 10);
      EXPECT_LE(b.center.x, 20);
      for (int k = 1; k < 3; ++k) {
        EXPECT_GE(b.center[k] - b.size[k] / 2, -1e-4f);
        EXPECT_LE(b.center[k] + b.size[k] / 2, 30 + 1e-4f);
      }
    }
    // Each wall's strips leave an opening of 2 to 8 by 2 to 8: the area they cover.
    float area = 0;
    for (const BoxSpec& b : boxes)
      if (b.center.x == boxes[0].center.x) area += b.size.y * b.size.z;
    EXPECT_GE(30 * 30 - area, 4 - 1e-2f);
    EXPECT_LE(30 * 30 - area, 64 + 1e-2f);
    xs.push_back(boxes[0].center.x);
  }
  EXPECT_GT(*std::max_element(xs.begin(), xs.end()) - *std::min_element(xs.begin(), xs.end()), 5);
  w.set_count(1), w.set_min_position(15), w.set_max_position(15);
  w.set_min_opening(1.6f), w.set_max_opening(1.6f), w.set_square_opening(true);
  w.set_min_opening_center(15.25f), w.set_max_opening_center(15.25f);
  const std::vector<BoxSpec> fixed = DrawWalls(s, &rng);
  EXPECT_EQ(fixed.size(), 4u);
  for (const BoxSpec& b : fixed) EXPECT_EQ(b.center.x, 15);
  EXPECT_FLOAT_EQ(fixed[0].size.y, 14.45f);  // y in [0, 14.45]
}

// Mixture members: the scenario as trained with each member merged in, repeated fields
// appended, the training overlay applied first; none keeps the mixture.
TEST(MixtureMembersTest, MergesEachMemberOntoTheTrainedScenario) {
  Scenario s;
  s.set_arena_size(40);
  s.add_obstacles()->mutable_size()->set_x(1);
  s.mutable_training()->mutable_agents()->set_count(7);
  s.add_mixture();
  Scenario& wide = *s.add_mixture();
  wide.set_arena_size(60);
  wide.add_obstacles()->mutable_size()->set_x(3);
  EXPECT_EQ(MixtureMembers(s).size(), 2u);
  const std::vector<Scenario> members = MixtureMembers(TrainingScenario(s));
  ASSERT_EQ(members.size(), 2u);
  EXPECT_EQ(members[0].arena_size(), 40);
  EXPECT_EQ(members[1].arena_size(), 60);
  ASSERT_EQ(members[1].obstacles_size(), 2);
  EXPECT_EQ(members[1].obstacles(1).size().x(), 3);
  for (const Scenario& m : members) {
    EXPECT_EQ(m.agents().count(), 7);  // the overlay's
    EXPECT_EQ(m.mixture_size(), 0);
    EXPECT_FALSE(m.has_training());
  }
  Scenario plain;
  plain.set_arena_size(40);
  ASSERT_EQ(MixtureMembers(plain).size(), 1u);
  EXPECT_EQ(MixtureMembers(plain)[0].SerializeAsString(), plain.SerializeAsString());
}

using swarm::test::RunCommand;

const std::string kSim = SWARM_BINARY_DIR "/tools/swarm_sim";

TEST_F(ScenarioFileTest, SwarmSimRejectsBadFilesNamingTheField) {
  for (const BadFile& bad : kBadFiles) {
    SCOPED_TRACE(bad.name);
    const std::string path = Write(bad.name, bad.text);
    std::string out;
    const int status = RunCommand(kSim + " --scenario '" + path + "' --quiet", &out);
    EXPECT_NE(status, 0) << out;
    EXPECT_NE(status, -1) << out;  // exited, not killed
    EXPECT_PRED2(Contains, out, bad.field);
    EXPECT_PRED2(Contains, out, path + ":" + std::to_string(bad.line) + ":");
  }
}

TEST(SwarmSimTest, HelpExitsZeroAndUnknownOptionTwo) {
  std::string out;
  EXPECT_EQ(RunCommand(kSim + " --help", &out), 0) << out;
  EXPECT_PRED2(Contains, out, "usage: swarm_sim");
  EXPECT_EQ(RunCommand(kSim + " --no-such-option", &out), 2) << out;
  EXPECT_PRED2(Contains, out, "--no-such-option");
  EXPECT_EQ(RunCommand(kSim, &out), 2) << out;  // --scenario is required
  EXPECT_PRED2(Contains, out, "--scenario");
}

}  // namespace
}  // namespace swarm
