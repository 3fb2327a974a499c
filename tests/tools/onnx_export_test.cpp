// Tests for tools/onnx_export.h and swarm_export, through the binaries: checkpoints with
// random weights and a normaliser far from identity (some features clipped) are exported,
// flown by swarm_sim --policy with --policy-io, and onnx_export_check.py (Debian's python3
// with python3-onnx) checks each model and evaluates it on what swarm_sim fed the policy:
// PPO and SAC, feed-forward and recurrent. Bad input exits non-zero with the reason logged.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "common/log.h"
#include "common/rng.h"
#include "learner/checkpoint.h"
#include "learner/trainer.h"
#include "tests/run_command.h"
#include "world/scenario.h"
#include "world/world_model.h"

namespace swarm {
namespace {

namespace fs = std::filesystem;
using test::RunCommand;

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// 5 drones, one placed target, 100 steps, every observation block there: 3 episodes give
// 1500 observations.
Scenario Small() {
  Scenario s;
  s.set_name("onnx_small");
  s.set_arena_size(20);
  s.set_episode_steps(100);
  s.mutable_agents()->set_count(5);
  s.mutable_sensing()->set_tof_sensors(6);
  s.mutable_sensing()->set_histogram_bins(4);
  s.mutable_sensing()->set_nearest_neighbours(2);
  s.mutable_targets()->set_count(1);
  auto* p = s.mutable_targets()->add_placed()->mutable_position();
  p->set_x(10), p->set_y(10), p->set_z(10);
  ValidateScenario(s, nullptr);
  return s;
}

// "direction:3,distance:1,...": the layout onnx_export_check.py expects in the metadata.
std::string LayoutArg(const Scenario& s) {
  const ObservationLayout layout(s);
  std::string out;
  for (const ObservationBlockInfo& b : kObservationBlocks) {
    if (!out.empty()) out += ",";
    out += fmt::format("{}:{}", b.name, (layout.*b.block).width);
  }
  return out;
}

class OnnxExportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("onnx_export_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A checkpoint of `algorithm` over Small(): untrained networks whose weights are then drawn
  // from U(-0.4, 0.4), so actions are far from zero, and a normaliser with means up to 0.3
  // and standard deviations 0.5-2, every seventh 0.01 (clipped at +-10 for most values).
  std::string Checkpoint(Algorithm algorithm, int lstm_size, ActivationKind activation) {
    const Scenario scenario = Small();
    CheckpointState st;
    TrainConfig* c = st.mutable_config();
    c->set_algorithm(algorithm);
    c->mutable_network()->add_hidden(16);
    c->mutable_network()->add_hidden(12);
    c->mutable_network()->set_lstm_size(lstm_size);
    c->mutable_network()->set_activation(activation);
    const int obs = ObservationSize(scenario);
    MakeTrainer(*c, obs, kActionSize, 7)->SaveState(&st);
    *st.mutable_scenario() = scenario;
    Rng rng(11);
    for (float& w : *st.mutable_weights()) w = static_cast<float>(rng.Uniform(-0.4, 0.4));
    ObservationStats* stats = st.mutable_obs_stats();
    stats->set_count(1000);
    for (int k = 0; k < obs; ++k) {
      const double sd = k % 7 == 3 ? 0.01 : rng.Uniform(0.5, 2.0);
      stats->set_mean(k, rng.Uniform(-0.3, 0.3));
      stats->set_m2(k, sd * sd * stats->count());
    }
    st.set_steps(123456);
    st.set_updates(42);
    fs::create_directories(dir_ / "ckpt");
    return WriteCheckpoint((dir_ / "ckpt").string(), st, 1);
  }

  static std::string Tool(const std::string& name) {
    return std::string(SWARM_BINARY_DIR) + "/tools/" + name;
  }

  // Exports `ckpt`, flies it for 3 episodes recording the policy's inputs and outputs, and
  // has onnx_export_check.py compare the model with them.
  void ExportAndCompare(const std::string& ckpt, const std::string& algorithm) {
    const std::string model = (dir_ / "policy.onnx").string(), io = (dir_ / "io.bin").string();
    std::string out;
    ASSERT_EQ(RunCommand(Tool("swarm_export") + " " + ckpt + " --onnx " + model, &out), 0) << out;
    ASSERT_EQ(RunCommand(Tool("swarm_sim") + " --policy " + ckpt +
                             " --episodes 3 --quiet --policy-io " + io,
                         &out),
              0)
        << out;
    ASSERT_TRUE(fs::exists("/usr/bin/python3")) << "needs Debian's python3 with python3-onnx";
    const int rc = RunCommand("/usr/bin/python3 " + std::string(SWARM_SOURCE_DIR) +
                                  "/tests/tools/onnx_export_check.py " + model + " " + io +
                                  " --layout " + LayoutArg(Small()) + " --algorithm " + algorithm,
                              &out);
    std::cout << out;  // the measured difference, for docs/export.md
    EXPECT_EQ(rc, 0) << out;
    EXPECT_PRED2(Contains, out, "over 1500 observations");
  }

  fs::path dir_;
};

TEST_F(OnnxExportTest, FeedForwardPpoActsAsSwarmSim) {
  ExportAndCompare(Checkpoint(PPO, 0, TANH), "PPO");
}

TEST_F(OnnxExportTest, RecurrentPpoActsAsSwarmSim) {
  ExportAndCompare(Checkpoint(PPO, 8, TANH), "PPO");
}

TEST_F(OnnxExportTest, FeedForwardSacActsAsSwarmSim) {
  ExportAndCompare(Checkpoint(SAC, 0, RELU), "SAC");
}

TEST_F(OnnxExportTest, RecurrentSacActsAsSwarmSim) {
  ExportAndCompare(Checkpoint(SAC, 8, RELU), "SAC");
}

// A missing or truncated checkpoint and an unwritable output: exit 1, the reason logged, and
// nothing left at the output path; no CHECKPOINT or --onnx: the usage and exit 2.
TEST_F(OnnxExportTest, BadInputIsRefusedWithTheReason) {
  const std::string ckpt = Checkpoint(PPO, 0, TANH);
  const std::string model = (dir_ / "policy.onnx").string();
  std::string out;
  EXPECT_EQ(
      RunCommand(Tool("swarm_export") + " " + (dir_ / "none.pb").string() + " --onnx " + model,
                 &out),
      1);
  EXPECT_PRED2(Contains, out, "none.pb");
  EXPECT_PRED2(Contains, out, "[error]");

  const fs::path cut = dir_ / "cut.pb";
  fs::copy_file(ckpt, cut);
  fs::resize_file(cut, fs::file_size(cut) / 2);
  EXPECT_EQ(RunCommand(Tool("swarm_export") + " " + cut.string() + " --onnx " + model, &out), 1);
  EXPECT_PRED2(Contains, out, "cut.pb");
  EXPECT_FALSE(fs::exists(model));

  const std::string nowhere = (dir_ / "no-such-dir/policy.onnx").string();
  EXPECT_EQ(RunCommand(Tool("swarm_export") + " " + ckpt + " --onnx " + nowhere, &out), 1);
  EXPECT_PRED2(Contains, out, "no-such-dir");
  EXPECT_EQ(RunCommand(Tool("swarm_export") + " " + ckpt + " --onnx " + dir_.string(), &out), 1);
  EXPECT_PRED2(Contains, out, "[error]");

  EXPECT_EQ(RunCommand(Tool("swarm_export") + " --onnx " + model, &out), 2);
  EXPECT_PRED2(Contains, out, "usage: swarm_export");
  EXPECT_EQ(RunCommand(Tool("swarm_export") + " " + ckpt, &out), 2);
  EXPECT_PRED2(Contains, out, "--onnx");
  EXPECT_EQ(RunCommand(Tool("swarm_export") + " --help", &out), 0);
  EXPECT_PRED2(Contains, out, "metadata_props");
}

}  // namespace
}  // namespace swarm
