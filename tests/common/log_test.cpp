// Logging: level names, the pattern that names the process, rate-limited warnings.
#include "common/log.h"

#include <gtest/gtest.h>

#include <thread>

namespace swarm::log {
namespace {

TEST(Log, ParsesEveryLevelNameAndRefusesOthers) {
  EXPECT_EQ(ParseLevel("trace"), spdlog::level::trace);
  EXPECT_EQ(ParseLevel("debug"), spdlog::level::debug);
  EXPECT_EQ(ParseLevel("info"), spdlog::level::info);
  EXPECT_EQ(ParseLevel("warn"), spdlog::level::warn);
  EXPECT_EQ(ParseLevel("error"), spdlog::level::err);
  EXPECT_EQ(ParseLevel("off"), spdlog::level::off);
  EXPECT_FALSE(ParseLevel("warning").has_value());
  EXPECT_FALSE(ParseLevel("").has_value());
}

TEST(Log, ThePatternNamesTheRoleAndTheIncarnation) {
  EXPECT_EQ(Pattern("swarm_actor", 0xab),
            "[%Y-%m-%d %H:%M:%S.%e] [swarm_actor 00000000000000ab] [%l] %v");
  EXPECT_EQ(Pattern("swarm_sim", 0), "[%Y-%m-%d %H:%M:%S.%e] [swarm_sim] [%l] %v");
  EXPECT_EQ(Pattern("a%b", 0), "[%Y-%m-%d %H:%M:%S.%e] [a%%b] [%l] %v");
}

TEST(Log, ARateLimitedWarningIsDueOncePerIntervalWithTheCountSinceTheLast) {
  // 2 s: far longer than five calls take even on a loaded machine.
  RateLimited limit(std::chrono::seconds(2));
  int64_t repeats = -1;
  EXPECT_TRUE(limit.Due(&repeats));
  EXPECT_EQ(repeats, 0);
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(limit.Due(&repeats));
  std::this_thread::sleep_for(std::chrono::milliseconds(2100));
  EXPECT_TRUE(limit.Due(&repeats));
  EXPECT_EQ(repeats, 5);
}

}  // namespace
}  // namespace swarm::log
