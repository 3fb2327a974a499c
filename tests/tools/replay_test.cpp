// Replay files: sealed with a format, version and checksum, so that what swarm_replay draws
// or prints is what swarm_sim recorded, or a clear refusal.
#include "tools/replay.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "common/atomic_file.h"

namespace swarm {
namespace {

Replay Sample() {
  Replay r;
  r.mutable_scenario()->set_name("tiny");
  ReplayFrame* f = r.add_episodes()->add_frames();
  f->set_step(3);
  for (float x : {1.0f, 2.0f, 3.0f, 4.5f, 5.5f, 6.5f}) f->add_agents(x);
  return r;
}

// ReadReplay's message for `bytes` written to a file, empty if it reads.
std::string RefusalOf(const std::string& bytes) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("swarm_replay_test_" + std::to_string(::getpid()) + ".pb"))
                               .string();
  EXPECT_EQ(WriteFileAtomically(path, bytes), "");
  std::string why;
  try {
    ReadReplay(path);
  } catch (const std::runtime_error& e) {
    why = e.what();
  }
  std::filesystem::remove(path);
  return why;
}

TEST(ReplayFile, RoundTripsAndRefusesWhatWasAltered) {
  const std::string sealed = SealReplay(Sample());
  EXPECT_EQ(RefusalOf(sealed), "");
  // One coordinate changed in the file: the checksum no longer holds.
  const std::string good = Sample().SerializeAsString();
  std::string altered = sealed;
  const size_t at = altered.find(good) + good.size() - 2;
  altered[at] = static_cast<char>(altered[at] ^ 0x40);
  EXPECT_NE(RefusalOf(altered).find("checksum mismatch"), std::string::npos);
  EXPECT_NE(RefusalOf(sealed.substr(0, sealed.size() / 2)).find("swarm replay"), std::string::npos);
  // The bare Replay that older builds wrote, and a text file, are not replays.
  EXPECT_NE(RefusalOf(good).find("not a swarm replay"), std::string::npos);
  EXPECT_NE(RefusalOf("name: \"x\"\n").find("not a swarm replay"), std::string::npos);
  // A NaN coordinate under a valid checksum.
  Replay nan = Sample();
  nan.mutable_episodes(0)->mutable_frames(0)->set_agents(4, std::nanf(""));
  EXPECT_NE(RefusalOf(SealReplay(nan)).find("episodes[0].frames[0].agents[4]: must be finite"),
            std::string::npos);
}

TEST(ReplayFile, DevicesAreRefusedWithoutReading) {
  try {
    ReadReplay("/dev/zero");
    ADD_FAILURE() << "/dev/zero read as a replay";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace swarm
