// The intake: each check rejects with its own reason, counted and logged under its own name.
#include "learner/intake.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <set>
#include <string>

#include "tests/common/log_capture.h"
#include "tests/learner/fragments.h"

namespace swarm {
namespace {

constexpr int kObs = 4, kAct = 3, kSteps = 4, kAgents = 2, kLstm = 2, kSeq = 2;

TrainConfig Config(bool recurrent) {
  TrainConfig c;
  c.set_time_horizon(16);
  c.set_max_policy_lag(2);
  if (recurrent) {
    c.mutable_network()->set_lstm_size(kLstm);
    c.mutable_network()->set_sequence_length(kSeq);
  }
  return c;
}

// A fragment that passes every check at version 5.
Fragment Valid(bool recurrent) {
  Fragment f = testing::ValidFragment(kSteps, kAgents, kObs, kAct, 0xabc, 5);
  if (recurrent) f.initial_state.assign(kSteps / kSeq * kAgents * 2 * kLstm, 0.0f);
  return f;
}

struct Case {
  Rejection reason;
  bool recurrent;
  std::function<void(Fragment*)> spoil;
};

const Case kCases[] = {
    {Rejection::kIncarnation, false, [](Fragment* f) { f->actor = 0; }},
    {Rejection::kSteps, false, [](Fragment* f) { f->steps = 17; }},
    {Rejection::kAgents, false, [](Fragment* f) { f->agents = 0; }},
    {Rejection::kObsSize, false, [](Fragment* f) { f->obs_size = kObs + 1; }},
    {Rejection::kActSize, false, [](Fragment* f) { f->act_size = kAct - 1; }},
    {Rejection::kPart, false, [](Fragment* f) { f->part = 1; }},
    {Rejection::kSequenceLength, true, [](Fragment* f) { f->steps = 3; }},
    {Rejection::kInitialState, true, [](Fragment* f) { f->initial_state.pop_back(); }},
    {Rejection::kObsLength, false, [](Fragment* f) { f->obs.pop_back(); }},
    {Rejection::kActionsLength, false, [](Fragment* f) { f->actions.pop_back(); }},
    {Rejection::kLogpLength, false, [](Fragment* f) { f->logp.pop_back(); }},
    {Rejection::kRewardsLength, false, [](Fragment* f) { f->rewards.pop_back(); }},
    {Rejection::kDonesLength, false, [](Fragment* f) { f->dones.pop_back(); }},
    {Rejection::kDoneFlag, false, [](Fragment* f) { f->dones[3] = 2; }},
    {Rejection::kFinalObsLength, false, [](Fragment* f) { f->dones[3] = 1; }},
    {Rejection::kNonFinite, false, [](Fragment* f) { f->rewards[2] = std::nanf(""); }},
    {Rejection::kNonFinite, false,
     [](Fragment* f) { f->episode_returns = {std::numeric_limits<float>::infinity()}; }},
    {Rejection::kActionRange, false, [](Fragment* f) { f->actions[1] = 1e3f; }},
    {Rejection::kRewardRange, false, [](Fragment* f) { f->rewards[0] = -1e5f; }},
    {Rejection::kObsRange, false, [](Fragment* f) { f->obs[7] = 1e7f; }},
    {Rejection::kLogpRange, false, [](Fragment* f) { f->logp[0] = -1e5f; }},
    {Rejection::kPolicyLag, false, [](Fragment* f) { f->policy_version = 6; }},  // future
    {Rejection::kPolicyLag, false, [](Fragment* f) { f->policy_version = 2; }},  // 3 behind
};

TEST(Intake, AValidFragmentPasses) {
  for (bool recurrent : {false, true}) {
    Intake intake(Config(recurrent), kObs, kAct);
    EXPECT_EQ(intake.Check(Valid(recurrent), 5), Rejection::kNone);
    EXPECT_EQ(intake.rejected_total(), 0);
    EXPECT_TRUE(intake.Rejected().empty());
  }
}

TEST(Intake, EachCheckRejectsUnderItsOwnName) {
  std::set<Rejection> seen;
  for (const Case& c : kCases) {
    const std::string name = RejectionName(c.reason);
    SCOPED_TRACE(name);
    testing::LogCapture log;
    Intake intake(Config(c.recurrent), kObs, kAct);
    Fragment f = Valid(c.recurrent);
    c.spoil(&f);
    EXPECT_EQ(intake.Check(f, 5), c.reason);
    EXPECT_EQ(intake.rejected(c.reason), 1);
    EXPECT_EQ(intake.rejected_total(), 1);
    const std::map<std::string, int64_t> want = {{name, 1}};
    EXPECT_EQ(intake.Rejected(), want);
    EXPECT_EQ(
        log.Count(c.reason == Rejection::kPolicyLag ? spdlog::level::info : spdlog::level::warn,
                  ": " + name),
        1);
    seen.insert(c.reason);
  }
  // The sequence check needs two fragments; every other reason has a case above.
  EXPECT_EQ(seen.size() + 1, static_cast<size_t>(Rejection::kCount) - 1);
}

TEST(Intake, ARepeatedOrOlderSequenceNumberIsRejectedAndAGapKept) {
  Intake intake(Config(false), kObs, kAct);
  Fragment f = Valid(false);
  f.sequence = 3;
  EXPECT_EQ(intake.Check(f, 5), Rejection::kNone);
  EXPECT_EQ(intake.Check(f, 5), Rejection::kSequence);
  f.sequence = 2;
  EXPECT_EQ(intake.Check(f, 5), Rejection::kSequence);
  EXPECT_EQ(intake.rejected(Rejection::kSequence), 2);
  f.sequence = 6;  // 4 and 5 lost on the way: counted, kept
  EXPECT_EQ(intake.Check(f, 5), Rejection::kNone);
  EXPECT_EQ(intake.sequence_gaps(), 1);
  f.actor = 0xdef, f.sequence = 0;  // another actor has its own numbers
  EXPECT_EQ(intake.Check(f, 5), Rejection::kNone);
}

TEST(Intake, NamesAreDistinct) {
  std::set<std::string> names;
  for (int r = 0; r < static_cast<int>(Rejection::kCount); ++r)
    names.insert(RejectionName(static_cast<Rejection>(r)));
  EXPECT_EQ(names.size(), static_cast<size_t>(Rejection::kCount));
}

TEST(Intake, RepeatedRejectionsAreCountedEachButWarnedOfOnce) {
  testing::LogCapture log;
  Intake intake(Config(false), kObs, kAct);
  Fragment f = Valid(false);
  f.rewards[0] = std::nanf("");
  for (int i = 0; i < 100; ++i) EXPECT_EQ(intake.Check(f, 5), Rejection::kNonFinite);
  EXPECT_EQ(intake.rejected(Rejection::kNonFinite), 100);
  EXPECT_EQ(log.Count(spdlog::level::warn, "non-finite"), 1);  // the next after 10 s
}

}  // namespace
}  // namespace swarm
