#include "common/nn/schedule.h"

#include <gtest/gtest.h>

namespace swarm::nn {
namespace {

TEST(ScheduledRate, ConstantIgnoresTheStep) {
  EXPECT_EQ(ScheduledRate(Schedule::kConstant, 3e-4f, 0, 100), 3e-4f);
  EXPECT_EQ(ScheduledRate(Schedule::kConstant, 3e-4f, 1000, 100), 3e-4f);
}

TEST(ScheduledRate, LinearDecaysToZeroAndStaysThere) {
  EXPECT_FLOAT_EQ(ScheduledRate(Schedule::kLinear, 1.0f, 0, 100), 1.0f);
  EXPECT_FLOAT_EQ(ScheduledRate(Schedule::kLinear, 2.0f, 25, 100), 1.5f);
  EXPECT_FLOAT_EQ(ScheduledRate(Schedule::kLinear, 2.0f, 50, 100), 1.0f);
  EXPECT_EQ(ScheduledRate(Schedule::kLinear, 2.0f, 100, 100), 0.0f);
  EXPECT_EQ(ScheduledRate(Schedule::kLinear, 2.0f, 150, 100), 0.0f);
  EXPECT_FLOAT_EQ(ScheduledRate(Schedule::kLinear, 2.0f, 7, 0), 2.0f);  // no horizon
}

TEST(ScheduledRate, LinearDecaysToItsFloorAndNeverRaises) {
  EXPECT_FLOAT_EQ(ScheduledRate(Schedule::kLinear, 0.3f, 0, 100, 0.1f), 0.3f);
  EXPECT_FLOAT_EQ(ScheduledRate(Schedule::kLinear, 0.3f, 50, 100, 0.1f), 0.2f);
  EXPECT_FLOAT_EQ(ScheduledRate(Schedule::kLinear, 0.3f, 100, 100, 0.1f), 0.1f);
  EXPECT_FLOAT_EQ(ScheduledRate(Schedule::kLinear, 0.3f, 900, 100, 0.1f), 0.1f);
  EXPECT_FLOAT_EQ(ScheduledRate(Schedule::kLinear, 0.05f, 50, 100, 0.1f), 0.05f);
  EXPECT_EQ(ScheduledRate(Schedule::kConstant, 0.3f, 100, 100, 0.1f), 0.3f);
}

}  // namespace
}  // namespace swarm::nn
