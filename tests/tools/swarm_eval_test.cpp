// Tests for tools/swarm_eval.cpp, through the binary: a suite of two small scenarios written
// here, its eval.json and eval.md, the same numbers on one thread as on two, a checkpoint
// refused where its observation does not fit, and bad options refused with exit status 2.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "learner/checkpoint.h"
#include "learner/trainer.h"
#include "tests/run_command.h"
#include "world/scenario.h"

namespace swarm {
namespace {

namespace fs = std::filesystem;
using google::protobuf::Struct;
using google::protobuf::Value;

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// 4 drones, one placed target, 40 steps; `extra` adds to it (sensing, obstacles).
std::string SmallScenario(const std::string& name, const std::string& extra) {
  return "name: \"" + name +
         "\"\narena_size: 20\nepisode_steps: 40\nagents { count: 4 }\n"
         "targets { count: 1 placed { position { x: 10 y: 10 z: 10 } } }\n" +
         extra;
}

class SwarmEvalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("swarm_eval_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "suite");
    Write("suite/small_a.pbtxt",
          SmallScenario("small_a", "sensing { histogram_bins: 4 tof_sensors: 0 }\n"));
    Write("suite/small_b.pbtxt",
          SmallScenario("small_b",
                        "sensing { histogram_bins: 4 tof_sensors: 6 }\n"
                        "obstacles { center { x: 5 y: 10 z: 10 } size { x: 2 y: 4 z: 4 } }\n"));
  }
  void TearDown() override { fs::remove_all(dir_); }

  void Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
  }
  static std::string Read(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  // Runs swarm_eval with `args`; its exit status, and what it logged into *output.
  int Eval(const std::string& args, std::string* output) {
    return swarm::test::RunCommand(std::string(SWARM_BINARY_DIR) + "/tools/swarm_eval " + args,
                                   output);
  }

  static Struct ParseJson(const std::string& text) {
    Struct s;
    const auto status = google::protobuf::util::JsonStringToMessage(text, &s);
    EXPECT_TRUE(status.ok()) << status.ToString() << "\n" << text;
    return s;
  }

  // The table rows of eval.md that start with `name`.
  static int Rows(const std::string& md, const std::string& name) {
    std::istringstream in(md);
    int rows = 0;
    for (std::string line; std::getline(in, line);) rows += line.rfind("| " + name + " |", 0) == 0;
    return rows;
  }

  fs::path dir_;
};

TEST_F(SwarmEvalTest, SuiteGivesAnEntryPerEpisodeAndARowPerScenario) {
  std::string out;
  const fs::path o = dir_ / "out";
  ASSERT_EQ(Eval("--scenarios " + (dir_ / "suite").string() + " --seeds 2 --episodes 2 --out " +
                     o.string(),
                 &out),
            0)
      << out;
  EXPECT_FALSE(Contains(out, "[warning]")) << out;
  const Struct json = ParseJson(Read(o / "eval.json"));
  const auto& scenarios = json.fields().at("scenarios").list_value();
  ASSERT_EQ(scenarios.values_size(), 2) << out;
  const char* names[] = {"small_a", "small_b"};
  for (int i = 0; i < 2; ++i) {
    const auto& sc = scenarios.values(i).struct_value().fields();
    EXPECT_EQ(sc.at("name").string_value(), names[i]);
    EXPECT_EQ(sc.at("status").string_value(), "ok");
    const auto& scripted = sc.at("controllers").struct_value().fields().at("scripted");
    const auto& episodes = scripted.struct_value().fields().at("episodes").list_value();
    ASSERT_EQ(episodes.values_size(), 4);  // 2 seeds x 2 episodes, seed by seed
    for (int k = 0; k < 4; ++k) {
      const auto& e = episodes.values(k).struct_value().fields();
      EXPECT_EQ(e.at("seed").number_value(), 1 + k / 2);
      const auto& r = e.at("result").struct_value().fields();
      EXPECT_EQ(r.at("episode").number_value(), k % 2);
      EXPECT_EQ(r.at("steps").number_value(), 40);
      EXPECT_EQ(r.at("agents").number_value(), 4);
      EXPECT_TRUE(r.contains("mean_speed"));
    }
    // The summary's mean is the mean of the episodes'.
    double mean = 0;
    for (const Value& e : episodes.values())
      mean += e.struct_value()
                  .fields()
                  .at("result")
                  .struct_value()
                  .fields()
                  .at("surround_fraction")
                  .number_value() /
              4;
    const auto& summary = scripted.struct_value().fields().at("summary").struct_value().fields();
    EXPECT_NEAR(summary.at("surround_fraction").struct_value().fields().at("mean").number_value(),
                mean, 1e-5);
    EXPECT_GT(fs::file_size(o / (std::string(names[i]) + ".png")), 1000u);
    // The 3D viewer of the first seed's episode: three.js and the replay inlined.
    const std::string page = Read(o / (std::string(names[i]) + ".html"));
    EXPECT_PRED2(Contains, page,
                 "const REPLAY = {\"scenario\":{\"name\":\"" + std::string(names[i]));
    EXPECT_PRED2(Contains, page, "REVISION=\"111\"");
    EXPECT_EQ(sc.at("view").string_value(), std::string(names[i]) + ".html");
  }
  const std::string md = Read(o / "eval.md");
  EXPECT_EQ(Rows(md, "small_a"), 1) << md;
  EXPECT_EQ(Rows(md, "small_b"), 1) << md;
  EXPECT_PRED2(Contains, md, "[png](small_a.png) [3D](small_a.html)");
  EXPECT_PRED2(Contains, md, "| scenario | surround | first surround step |");
}

TEST_F(SwarmEvalTest, TwoJobsGiveTheNumbersOfOne) {
  std::string out;
  const std::string common = " --scenarios " + (dir_ / "suite/small_a.pbtxt").string() + "," +
                             (dir_ / "suite/small_b.pbtxt").string() +
                             " --seeds 1,5-6 --no-pictures --out ";
  ASSERT_EQ(Eval("--jobs 1" + common + (dir_ / "one").string(), &out), 0) << out;
  ASSERT_EQ(Eval("--jobs 2" + common + (dir_ / "two").string(), &out), 0) << out;
  EXPECT_PRED2(Contains, out, "6 runs on 2 thread(s)");
  EXPECT_FALSE(Contains(out, "[warning]")) << out;
  EXPECT_EQ(Read(dir_ / "one/eval.md"), Read(dir_ / "two/eval.md"));
  const Struct one = ParseJson(Read(dir_ / "one/eval.json"));
  const Struct two = ParseJson(Read(dir_ / "two/eval.json"));
  EXPECT_EQ(one.fields().at("scenarios").DebugString(), two.fields().at("scenarios").DebugString());
  EXPECT_EQ(one.fields().at("scenarios").list_value().values_size(), 2);
}

// A checkpoint trained on small_a's observation (no ToF) is refused on small_b (6 ToF
// readings) with the block named; small_a still runs, against the scripted baseline.
TEST_F(SwarmEvalTest, MismatchedCheckpointIsRefusedWithThePartNamed) {
  const Scenario a = LoadScenario((dir_ / "suite/small_a.pbtxt").string());
  CheckpointState st;
  st.mutable_config()->mutable_network()->add_hidden(16);
  MakeTrainer(st.config(), ObservationSize(a), 3, 1)->SaveState(&st);
  *st.mutable_scenario() = a;
  fs::create_directories(dir_ / "ckpt");
  const std::string ckpt = WriteCheckpoint((dir_ / "ckpt").string(), st, 1);
  std::string out;
  const fs::path o = dir_ / "out";
  EXPECT_EQ(Eval("--policy " + ckpt + " --baseline scripted --scenarios " +
                     (dir_ / "suite").string() + " --seeds 2 --no-pictures --out " + o.string(),
                 &out),
            1)
      << out;
  EXPECT_PRED2(Contains, out,
               "checkpoint " + ckpt +
                   " expects 0 ToF readings (tof block width 0), scenario small_b gives 6 (tof "
                   "block width 6)");
  const std::string md = Read(o / "eval.md");
  EXPECT_PRED2(Contains, md, "| small_b | **refused** |");
  EXPECT_PRED2(Contains, md, "small_b: checkpoint " + ckpt + " expects 0 ToF readings");
  EXPECT_EQ(Rows(md, "small_a"), 1);
  EXPECT_PRED2(Contains, md, "| learned / scripted |");
  const Struct json = ParseJson(Read(o / "eval.json"));
  const auto& scenarios = json.fields().at("scenarios").list_value();
  ASSERT_EQ(scenarios.values_size(), 2);
  const auto& ran = scenarios.values(0).struct_value().fields();
  EXPECT_EQ(ran.at("status").string_value(), "ok");
  EXPECT_TRUE(ran.contains("surround_ratio"));
  const auto& flyers = ran.at("controllers").struct_value().fields();
  for (const char* f : {"policy", "scripted"})
    EXPECT_EQ(flyers.at(f).struct_value().fields().at("episodes").list_value().values_size(), 2)
        << f;
  const auto& refused = scenarios.values(1).struct_value().fields();
  EXPECT_EQ(refused.at("status").string_value(), "refused");
  EXPECT_PRED2(Contains, refused.at("reason").string_value(), "tof block width 6");
}

// --set merges into every scenario: 7-step episodes here, and a scenario event's table.
TEST_F(SwarmEvalTest, SetChangesEveryScenario) {
  std::string out;
  const fs::path o = dir_ / "out";
  ASSERT_EQ(Eval("--scenarios " + (dir_ / "suite").string() + " --seeds 1 --no-pictures --out " +
                     o.string() + " --set 'episode_steps: 7' --set 'events { step: 3 }'",
                 &out),
            0)
      << out;
  const std::string json = Read(o / "eval.json");
  EXPECT_PRED2(Contains, json, "\"steps\": 7,");
  EXPECT_FALSE(Contains(json, "\"steps\": 40,"));
  const std::string md = Read(o / "eval.md");
  EXPECT_PRED2(Contains, md, "## Scenario events");
  EXPECT_PRED2(Contains, md, "| small_a | 1 | 3 |");
  EXPECT_PRED2(Contains, md, "| small_b | 1 | 3 |");
}

TEST_F(SwarmEvalTest, BadInputIsRefusedWithStatus2) {
  const std::string suite = " --scenarios " + (dir_ / "suite").string();
  struct Bad {
    std::string args, says;
  };
  const Bad bad[] = {
      {"--scenarios " + (dir_ / "missing.pbtxt").string(), "no such scenario file or folder"},
      {suite + " --seeds 1,x", "'x' in '1,x' is not a seed"},
      {suite + " --seeds 0", "0 seeds"},
      {suite + " --seeds 3,1-4", "seed 3 is given twice"},
      {suite + " --seeds 5-2", "'5-2'"},
      {suite + " --baseline scripted", "give --policy CHECKPOINT"},
      {suite + " --baseline random --policy x.pb", "--baseline takes only 'scripted'"},
      {suite + " --policy " + (dir_ / "none.pb").string(), "none.pb"},
      {suite + " --jobs 0", "--jobs must be at least 1"},
      {suite + " --frobnicate", "unknown option --frobnicate"},
      {suite + " --set 'physics { lin: 1 }'", "--set: not a scenario in protobuf text format"},
      {suite + " --set 'physics { linear_drag: 80 }'", "physics.linear_drag: must be below"},
  };
  for (const Bad& b : bad) {
    std::string out;
    EXPECT_EQ(Eval(b.args + " --out " + (dir_ / "out").string(), &out), 2) << b.args << "\n" << out;
    EXPECT_PRED2(Contains, out, b.says) << b.args;
  }
  Write("suite/broken.pbtxt", "arena_size: 20\nagents { radios: 1 }\n");
  std::string out;
  EXPECT_EQ(Eval(suite + " --out " + (dir_ / "out").string(), &out), 2) << out;
  EXPECT_PRED2(Contains, out, "broken.pbtxt:2:");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  EXPECT_EQ(Eval("--help", &out), 0);
  EXPECT_PRED2(Contains, out, "usage: swarm_eval");
}

}  // namespace
}  // namespace swarm
