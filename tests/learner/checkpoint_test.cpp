#include "learner/checkpoint.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "world/scenario.h"

namespace swarm {
namespace {

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("swarm_ckpt_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  static CheckpointState State(int updates) {
    CheckpointState s;
    s.set_run_id("run");
    s.set_updates(updates);
    s.set_steps(1000 * updates);
    for (int i = 0; i < 1000; ++i) s.add_weights(0.001f * i - 0.3f);
    s.add_rng_state(42);
    s.mutable_scenario()->set_name("s");  // a learner's checkpoint has both
    s.set_obs_size(ObservationSize(s.scenario()));
    s.set_act_size(3);
    s.mutable_config()->mutable_network()->add_hidden(64);
    return s;
  }
  std::filesystem::path dir_;
};

TEST_F(CheckpointTest, RoundTripIsExact) {
  const CheckpointState s = State(7);
  const std::string path = WriteCheckpoint(dir_.string(), s, 3);
  const CheckpointState r = ReadCheckpoint(path);
  EXPECT_EQ(r.SerializeAsString(), s.SerializeAsString());
  EXPECT_EQ(LatestCheckpoint(dir_.string()), path);
}

TEST_F(CheckpointTest, KeepsTheLastK) {
  for (int u = 1; u <= 5; ++u) WriteCheckpoint(dir_.string(), State(u), 2);
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir_)) {
    ++files;
    EXPECT_EQ(e.path().extension(), ".pb");  // no temporary files left behind
  }
  EXPECT_EQ(files, 2);
  EXPECT_EQ(ReadCheckpoint(LatestCheckpoint(dir_.string())).updates(), 5);
}

TEST_F(CheckpointTest, TruncatedFileIsRefusedByName) {
  const std::string path = WriteCheckpoint(dir_.string(), State(3), 3);
  const auto size = std::filesystem::file_size(path);
  for (auto keep : {size - 1, size / 2, size_t{10}, size_t{0}}) {
    std::filesystem::resize_file(path, keep);
    try {
      ReadCheckpoint(path);
      ADD_FAILURE() << "a checkpoint cut to " << keep << " bytes was accepted";
    } catch (const CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
}

TEST_F(CheckpointTest, FlippedByteIsRefused) {
  const std::string path = WriteCheckpoint(dir_.string(), State(3), 3);
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(static_cast<std::streamoff>(std::filesystem::file_size(path) / 2));
  f.put('\x5a');
  f.close();
  EXPECT_THROW(ReadCheckpoint(path), CheckpointError);
}

TEST_F(CheckpointTest, ForeignFileIsRefused) {
  const std::string path = (dir_ / "ckpt-000000001.pb").string();
  std::ofstream(path) << "name: \"exp3_wall\"\narena_size: 50\n";
  try {
    ReadCheckpoint(path);
    ADD_FAILURE() << "a text file was accepted as a checkpoint";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("not a swarm checkpoint"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadCheckpoint((dir_ / "missing.pb").string()), CheckpointError);
}

// ReadCheckpoint's message for the checkpoint at `path`, empty if it reads.
std::string RefusalOf(const std::string& path) {
  try {
    ReadCheckpoint(path);
  } catch (const CheckpointError& e) {
    return e.what();
  }
  return "";
}

// What WriteCheckpoint checksums is checked inside too: an edited checkpoint with a valid
// checksum is refused naming the field, before the world or the learner see it.
TEST_F(CheckpointTest, ContentIsCheckedAsFilesAre) {
  CheckpointState nan = State(1);
  nan.set_weights(17, std::nanf(""));
  EXPECT_NE(RefusalOf(WriteCheckpoint(dir_.string(), nan, 9)).find("weights[17]: must be finite"),
            std::string::npos);
  CheckpointState arena = State(2);
  arena.mutable_scenario()->set_arena_size(-5);
  const std::string e = RefusalOf(WriteCheckpoint(dir_.string(), arena, 9));
  EXPECT_NE(e.find("arena_size: must be in [0.001, 10000]"), std::string::npos) << e;
  CheckpointState obs = State(3);
  obs.set_obs_size(5);  // not the scenario's
  EXPECT_NE(RefusalOf(WriteCheckpoint(dir_.string(), obs, 9)).find("is not its scenario's"),
            std::string::npos);
  CheckpointState config = State(4);
  config.mutable_config()->set_learning_rate(-1);
  EXPECT_NE(RefusalOf(WriteCheckpoint(dir_.string(), config, 9)).find("learning_rate"),
            std::string::npos);
  CheckpointState act = State(5);
  act.set_act_size(-3);
  EXPECT_NE(RefusalOf(WriteCheckpoint(dir_.string(), act, 9)).find("act_size: must be in [1, 64]"),
            std::string::npos);
  CheckpointState bare = State(6);
  bare.clear_config();
  EXPECT_NE(RefusalOf(WriteCheckpoint(dir_.string(), bare, 9)).find("not a learner's checkpoint"),
            std::string::npos);
}

// Not a regular file (/dev/zero was read for ever), or too big: refused without reading.
TEST_F(CheckpointTest, DevicesAndHugeFilesAreRefused) {
  EXPECT_NE(RefusalOf("/dev/zero").find("not a regular file"), std::string::npos);
  const std::string big = (dir_ / "ckpt-000000009.pb").string();
  std::ofstream(big).close();
  std::filesystem::resize_file(big, kMaxCheckpointBytes + 1);  // sparse
  EXPECT_NE(RefusalOf(big).find("more than the 2000 MiB"), std::string::npos);
}

}  // namespace
}  // namespace swarm
