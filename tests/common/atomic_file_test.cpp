// The one atomic writer: the file is replaced whole or not at all, with a clear error.
#include "common/atomic_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/common/log_capture.h"

namespace swarm {
namespace {

std::string Read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("atomic_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(AtomicFileTest, WritesAndReplacesLeavingNoTemporaryFile) {
  const std::string path = (dir_ / "status.json").string();
  EXPECT_EQ(WriteFileAtomically(path, "first, and longer than the second\n"), "");
  EXPECT_EQ(Read(path), "first, and longer than the second\n");
  const std::string binary("a\0b", 3);
  EXPECT_EQ(WriteFileAtomically(path, binary), "");
  EXPECT_EQ(Read(path), binary);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir_),
                          std::filesystem::directory_iterator()),
            1);
}

TEST_F(AtomicFileTest, AFolderThatIsNotThereIsNamedInTheErrorAndNothingIsWritten) {
  const std::string path = (dir_ / "missing" / "ckpt.pb").string();
  const std::string error = WriteFileAtomically(path, "x");
  EXPECT_NE(error.find(path + ".tmp: cannot create"), std::string::npos) << error;
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST_F(AtomicFileTest, OrLogSaysWhatFailedAsAnError) {
  const std::string path = (dir_ / "missing" / "eval.md").string();
  const testing::LogCapture log;
  EXPECT_FALSE(WriteFileAtomicallyOrLog(path, "x"));
  EXPECT_EQ(log.Count(spdlog::level::err, path + ".tmp: cannot create"), 1);
  EXPECT_TRUE(WriteFileAtomicallyOrLog((dir_ / "eval.md").string(), "x"));
}

TEST_F(AtomicFileTest, AFailedRenameKeepsTheOldFileAndRemovesTheTemporary) {
  // A folder where the file should be: the rename fails, the folder stays as it was.
  const std::filesystem::path target = dir_ / "taken";
  std::filesystem::create_directories(target / "inside");
  const std::string error = WriteFileAtomically(target.string(), "x");
  EXPECT_NE(error.find("rename failed"), std::string::npos) << error;
  EXPECT_TRUE(std::filesystem::is_directory(target / "inside"));
  EXPECT_FALSE(std::filesystem::exists(target.string() + ".tmp"));
}

}  // namespace
}  // namespace swarm
