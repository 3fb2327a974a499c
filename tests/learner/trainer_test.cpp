// What both trainers share: the schedule of their coefficients and the generator's state in
// a checkpoint.
#include "learner/trainer.h"

#include <gtest/gtest.h>

#include "common/nn/schedule.h"

namespace swarm {
namespace {

TrainConfig WithSchedule(LearningRateSchedule schedule) {
  TrainConfig c;
  c.set_schedule(schedule);
  return c;
}

TEST(Scheduled, ConstantIsTheBase) {
  const TrainConfig c = WithSchedule(CONSTANT);
  for (double progress : {0.0, 0.3, 1.0}) EXPECT_EQ(Scheduled(c, 0.7f, progress, 0.1f), 0.7f);
}

TEST(Scheduled, LinearGoesFromTheBaseToTheFloorOverTheRun) {
  const TrainConfig c = WithSchedule(LINEAR);
  EXPECT_EQ(Scheduled(c, 0.7f, 0), 0.7f);
  EXPECT_FLOAT_EQ(Scheduled(c, 0.7f, 0.5), 0.35f);
  EXPECT_EQ(Scheduled(c, 0.7f, 1), 0.0f);
  EXPECT_FLOAT_EQ(Scheduled(c, 0.3f, 0.5, 0.1f), 0.2f);
  EXPECT_FLOAT_EQ(Scheduled(c, 0.3f, 1, 0.1f), 0.1f);
  // The run's progress as a billion steps of nn::ScheduledRate.
  EXPECT_EQ(Scheduled(c, 0.7f, 0.25, 0.1f),
            nn::ScheduledRate(nn::Schedule::kLinear, 0.7f, 250000000, 1000000000, 0.1f));
}

TEST(RngState, StateRoundTripsThroughACheckpoint) {
  Rng a(42);
  for (int i = 0; i < 5; ++i) a.Next();
  CheckpointState st;
  st.add_rng_state(7);  // replaced, not appended to
  SaveRng(a, &st);
  ASSERT_EQ(st.rng_state_size(), Rng::kStateWords);
  Rng b(1);
  ASSERT_TRUE(LoadRng(st, &b));
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a.Next(), b.Next()) << i;
}

TEST(RngState, LoadRefusesAStateOfTheWrongSize) {
  Rng a(42);
  CheckpointState st;
  SaveRng(a, &st);
  st.add_rng_state(1);
  Rng b(3), untouched(3);
  EXPECT_FALSE(LoadRng(st, &b));
  st.clear_rng_state();
  EXPECT_FALSE(LoadRng(st, &b));
  EXPECT_EQ(b.Next(), untouched.Next());
}

}  // namespace
}  // namespace swarm
