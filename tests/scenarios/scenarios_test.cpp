// Every shipped scenario (scenarios/*.pbtxt and scenarios/validation/*.pbtxt) loads, builds a world
// and steps with finite observations and rewards.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "world/scenario.h"
#include "world/scripted.h"
#include "world/world.h"

namespace swarm {
namespace {

std::vector<std::string> ScenarioFiles() {
  std::vector<std::string> files;
  for (const auto& entry :
       std::filesystem::recursive_directory_iterator(std::string(SWARM_SOURCE_DIR) + "/scenarios"))
    if (entry.path().extension() == ".pbtxt") files.push_back(entry.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

class ScenarioFilesTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ScenarioFilesTest, LoadsAndSteps) {
  const std::string path = GetParam();
  Scenario s;
  ASSERT_NO_THROW(s = LoadScenario(path)) << path;
  World w(s, s.seed());
  const int n = w.num_agents();
  ASSERT_EQ(n, s.agents().count());
  ASSERT_EQ(w.obs_size(), ObservationSize(s));
  std::vector<float> actions(3 * n), obs(static_cast<size_t>(n) * w.obs_size()), rewards(n);
  for (int step = 1; step <= 10; ++step) {
    ScriptedActions(w, actions);
    for (const float a : actions) ASSERT_TRUE(std::isfinite(a)) << "step " << step;
    w.Step(actions, obs, rewards);
    for (size_t i = 0; i < obs.size(); ++i)
      ASSERT_TRUE(std::isfinite(obs[i])) << "step " << step << " obs " << i;
    for (int a = 0; a < n; ++a) ASSERT_TRUE(std::isfinite(rewards[a])) << "step " << step;
    for (const Vec3f& p : w.agent_positions())
      ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  }
  EXPECT_EQ(w.step(), 10);
  EXPECT_GE(w.num_clusters(), 1);
  EXPECT_LE(w.num_clusters(), w.num_targets());
}

std::string TestName(const ::testing::TestParamInfo<std::string>& info) {
  std::string name = std::filesystem::path(info.param).stem().string();
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(Shipped, ScenarioFilesTest, ::testing::ValuesIn(ScenarioFiles()),
                         TestName);

TEST(ScenarioFilesListTest, FindsTheShippedFiles) {
  // The Table 1 and Table 2 scenarios at least: 3 + 6, and the wall of Experiment 3.
  const std::vector<std::string> files = ScenarioFiles();
  EXPECT_GE(files.size(), 10u);
  EXPECT_TRUE(std::any_of(files.begin(), files.end(),
                          [](const std::string& f) { return f.ends_with("/exp3_wall.pbtxt"); }));
  // The validation layouts of ./swarm train --restarts, in their folder.
  EXPECT_TRUE(std::any_of(files.begin(), files.end(), [](const std::string& f) {
    return f.ends_with("/validation/exp4_family.pbtxt");
  }));
}

}  // namespace
}  // namespace swarm
