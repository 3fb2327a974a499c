#include "learner/config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace swarm {
namespace {

std::string Write(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

std::string ErrorOf(const std::string& path) {
  try {
    LoadTrainConfig(path);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(TrainConfig, ShippedConfigsLoadWithThePapersValues) {
  const std::string dir = std::string(SWARM_SOURCE_DIR) + "/configs/";
  const TrainConfig ppo = LoadTrainConfig(dir + "ppo.pbtxt");
  EXPECT_EQ(ppo.algorithm(), PPO);
  EXPECT_EQ(ppo.batch_size(), 1024);  // Table 5
  EXPECT_EQ(ppo.buffer_size(), 10240);
  EXPECT_FLOAT_EQ(ppo.learning_rate(), 0.0007f);
  EXPECT_FLOAT_EQ(ppo.ppo().entropy_coef(), 0.007f);
  EXPECT_FLOAT_EQ(ppo.ppo().clip(), 0.3f);
  EXPECT_FLOAT_EQ(ppo.ppo().lambda(), 0.96f);
  EXPECT_EQ(ppo.ppo().epochs(), 2);
  EXPECT_EQ(ppo.network().hidden_size(), 2);
  const TrainConfig sac = LoadTrainConfig(dir + "sac.pbtxt");
  EXPECT_EQ(sac.batch_size(), 256);  // Table 6
  EXPECT_FLOAT_EQ(sac.sac().tau(), 0.005f);
  EXPECT_FLOAT_EQ(sac.sac().init_entropy_coef(), 0.9f);
  EXPECT_EQ(sac.sac().steps_per_update(), 3);
  EXPECT_EQ(sac.sac().buffer_init_steps(), 12);
  EXPECT_TRUE(sac.sac().save_replay_buffer());
  const TrainConfig cppo = LoadTrainConfig(dir + "cppo.pbtxt");
  EXPECT_EQ(cppo.network().hidden_size(), 3);  // Table 8
  EXPECT_EQ(cppo.network().hidden(0), 128);
  EXPECT_GT(cppo.network().lstm_size(), 0);
  const TrainConfig csac = LoadTrainConfig(dir + "csac.pbtxt");  // recurrent SAC
  EXPECT_EQ(csac.algorithm(), SAC);
  EXPECT_EQ(csac.network().hidden_size(), 2);  // Table 8
  EXPECT_EQ(csac.network().hidden(0), 128);
  EXPECT_EQ(csac.network().hidden(1), 128);
  EXPECT_EQ(csac.network().lstm_size(), 128);
  EXPECT_EQ(csac.network().sequence_length(), 16);
  EXPECT_EQ(csac.batch_size(), 256);  // Table 6
  EXPECT_FLOAT_EQ(csac.sac().tau(), 0.005f);
  EXPECT_TRUE(csac.sac().save_replay_buffer());
  EXPECT_EQ(LoadTrainConfig(dir + "tppo.pbtxt").algorithm(), TPPO);
}

TEST(TrainConfig, UnknownFieldNamesLineAndField) {
  const std::string e = ErrorOf(
      Write("swarm_cfg_unknown.pbtxt", "network { hidden: [64, 64] }\nlearnign_rate: 0.1\n"));
  EXPECT_NE(e.find("swarm_cfg_unknown.pbtxt:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("learnign_rate"), std::string::npos) << e;
}

TEST(TrainConfig, OutOfRangeFieldsNameLineAndField) {
  struct Case {
    std::string text, field;
    int line;
  } cases[] = {
      {"network { hidden: [64] }\nppo {\n  clip: 1.5\n}\n", "ppo.clip", 3},
      {"network { hidden: [64] }\nlearning_rate: -1\n", "learning_rate", 2},
      {"network { hidden: [64, 0] }\n", "network.hidden[1]", 1},
      {"network { }\n", "network.hidden", 1},
      {"network { hidden: [64] }\nbatch_size: 4096\nbuffer_size: 1024\n", "batch_size", 2},
      // Recurrent SAC trains on whole sequences, from a replay buffer of them.
      {"algorithm: SAC\nnetwork { hidden: [64] lstm_size: 8 sequence_length: 16 }\n"
       "batch_size: 8\n",
       "batch_size", 3},
      {"algorithm: SAC\nnetwork { hidden: [64] lstm_size: 8 sequence_length: 16 }\n"
       "batch_size: 64\nbuffer_size: 32\n",
       "buffer_size", 4},
      // Feed-forward SAC too: a replay buffer smaller than a batch never updates.
      {"algorithm: SAC\nnetwork { hidden: [64] }\nbatch_size: 256\nbuffer_size: 100\n",
       "buffer_size", 4},
      // Infinity is refused as NaN is.
      {"network { hidden: [64] }\nmax_grad_norm: inf\n", "max_grad_norm", 2},
      // Every float field, checked or not: NaN and infinity are refused anywhere.
      {"network { hidden: [64] }\nppo {\n  entropy_coef: nan\n}\n", "ppo.entropy_coef", 3},
      {"network { hidden: [64] init_log_std: -inf }\n", "network.init_log_std", 1},
      // At most kMaxHiddenLayers layers: a RunSpec's network must not exhaust an actor.
      {"network { hidden: [8, 8, 8, 8, 8, 8, 8, 8, 8] }\n", "network.hidden", 1},
  };
  for (const Case& c : cases) {
    const std::string e = ErrorOf(Write("swarm_cfg_range.pbtxt", c.text));
    EXPECT_NE(e.find("swarm_cfg_range.pbtxt:" + std::to_string(c.line) + ": " + c.field + ":"),
              std::string::npos)
        << c.text << " -> " << e;
  }
}

// swarm_learner --set: fields replace the file's, a list replaces the file's list, and a
// value out of range or a field that does not exist is refused naming the --set.
TEST(TrainConfig, SetReplacesFieldsAndIsChecked) {
  const std::string path = std::string(SWARM_SOURCE_DIR) + "/configs/ppo_fast.pbtxt";
  const TrainConfig base = LoadTrainConfig(path);
  const TrainConfig c = LoadTrainConfig(
      path, {"buffer_size: 10240", "network { hidden: [128, 128, 128] }", "ppo { epochs: 2 }"});
  EXPECT_EQ(c.buffer_size(), 10240);
  EXPECT_NE(base.buffer_size(), 10240);
  ASSERT_EQ(c.network().hidden_size(), 3);
  EXPECT_EQ(c.network().hidden(0), 128);
  EXPECT_EQ(c.ppo().epochs(), 2);
  EXPECT_FLOAT_EQ(c.ppo().clip(), base.ppo().clip());  // untouched fields stay the file's
  EXPECT_EQ(c.batch_size(), base.batch_size());
  auto error = [&](const std::string& text) {
    try {
      LoadTrainConfig(path, {text});
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string range = error("ppo { clip: 5 }");
  EXPECT_NE(range.find("with --set 'ppo { clip: 5 }'"), std::string::npos) << range;
  EXPECT_NE(range.find("ppo.clip"), std::string::npos) << range;
  const std::string unknown = error("bufer_size: 3");
  EXPECT_NE(unknown.find("--set"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("bufer_size"), std::string::npos) << unknown;
}

}  // namespace
}  // namespace swarm
