#include "learner/checkpoint.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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

}  // namespace
}  // namespace swarm
