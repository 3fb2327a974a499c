// The actor: fragments of the learner's share of a buffer; with a recurrent policy, of whole
// sequences, each with the state that entered its first step, reset where episodes end.
#include "actor/actor.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "common/in_process_channel.h"
#include "tests/common/cue_env.h"

namespace swarm {
namespace {

TrainConfig RecurrentConfig() {
  TrainConfig c;
  c.mutable_network()->add_hidden(8);
  c.mutable_network()->set_lstm_size(6);
  c.mutable_network()->set_sequence_length(4);
  c.set_time_horizon(22);  // not a multiple of 4: fragments round down to 20 steps
  c.set_buffer_size(1000);
  c.set_synchronous(true);
  return c;
}

// A snapshot of `config`'s network for the cue environment with every weight 0.1.
std::shared_ptr<PolicySnapshot> FlatSnapshot(const TrainConfig& config) {
  Rng init(3);
  GaussianPolicy policy(testing::CueEnv::kObs, 1, config.network(), &init);
  nn::ParameterSet params;
  policy.Register(&params);
  auto snapshot = std::make_shared<PolicySnapshot>();
  snapshot->weights.resize(params.size(), 0.1f);
  return snapshot;
}

// Publishes a copy of `snapshot` as `version`.
void PublishVersion(InProcessChannel* channel, const PolicySnapshot& snapshot, int64_t version) {
  auto next = std::make_shared<PolicySnapshot>(snapshot);
  next->version = version;
  channel->PublishPolicy(next);
}

// Runs `actor` on a thread of its own until destroyed, which closes the channel.
class ActorThread {
 public:
  ActorThread(Actor* actor, InProcessChannel* channel)
      : channel_(channel), thread_([this, actor] { actor->Run(stop_); }) {}
  ~ActorThread() {
    stop_ = true;
    channel_->Close();
    thread_.join();
  }

 private:
  std::atomic<bool> stop_{false};
  InProcessChannel* channel_;
  std::thread thread_;
};

TEST(Actor, FragmentSteps) {
  TrainConfig c = RecurrentConfig();
  EXPECT_EQ(FragmentSteps(c, 3), 20);
  EXPECT_EQ(FragmentSteps(c, 400), 4);     // buffer / agents = 3 (rounded up), one sequence
  EXPECT_EQ(FragmentSteps(c, 3, 30), 12);  // the learner's share: 10 steps, whole sequences
  c.mutable_network()->set_lstm_size(0);
  EXPECT_EQ(FragmentSteps(c, 3), 22);
  EXPECT_EQ(FragmentSteps(c, 400), 3);  // 3 x 400 >= 1000: one fragment fills the buffer
  EXPECT_EQ(FragmentSteps(c, 10, 50), 5);
  EXPECT_EQ(FragmentSteps(c, 10, 51), 6);
}

// An asynchronous actor cuts its fragments to the share of a buffer that the learner's latest
// weights ask for, and follows a new share from the next fragment on.
TEST(Actor, FragmentsFollowTheLearnersShare) {
  TrainConfig config;
  config.mutable_network()->add_hidden(8);
  config.set_time_horizon(64);
  config.set_buffer_size(600);
  const auto snapshot = FlatSnapshot(config);
  snapshot->fragment_samples = 100;  // a buffer of 600 shared by 6 actors
  InProcessChannel channel(1);
  channel.PublishPolicy(snapshot);
  Actor actor(std::make_unique<testing::CueEnv>(4, 5, 3), config, 42, 9, &channel);
  ActorThread running(&actor, &channel);
  auto take = [&] {
    Fragment f;
    while (!channel.Take(&f, std::chrono::milliseconds(100))) {
    }
    return f;
  };
  EXPECT_EQ(take().steps, 25);  // 100 agent-steps of 4 agents
  PolicySnapshot next = *snapshot;
  next.fragment_samples = 0;  // one actor: the whole buffer, 150 steps, at most the horizon
  PublishVersion(&channel, next, 1);
  // Fragments the actor began before it saw version 1 (at most the queued one and the one
  // it was making) keep the old share; the first of version 1 has the new one.
  Fragment f = take();
  for (int i = 0; i < 3 && f.policy_version == 0; ++i) {
    EXPECT_EQ(f.steps, 25);
    f = take();
  }
  EXPECT_EQ(f.policy_version, 1);
  EXPECT_EQ(f.steps, 64);
}

// Asynchronous: after max_policy_lag + 1 fragments on one version the actor waits for the
// next version, instead of making fragments the learner would drop for lag (and writing on
// to a learner that has stopped taking); after kStallWait without one it goes on.
TEST(Actor, WaitsForANewVersionAfterMaxPolicyLagPlusOneFragments) {
  TrainConfig config;
  config.mutable_network()->add_hidden(8);
  config.set_time_horizon(64);
  config.set_buffer_size(16);  // 4 steps of 4 agents
  config.set_max_policy_lag(2);
  const auto snapshot = FlatSnapshot(config);
  InProcessChannel channel(16);  // room for more than the actor may send
  channel.PublishPolicy(snapshot);
  Actor actor(std::make_unique<testing::CueEnv>(4, 5, 3), config, 42, 9, &channel);
  ActorThread running(&actor, &channel);
  // The actor can begin its wait on version 1 only after version 1 is published: the
  // lower bound for when its wait ends. (The test's Take of the third fragment may return
  // after the wait began.)
  auto published = std::chrono::steady_clock::now();
  for (int64_t version = 0; version < 2; ++version) {
    for (int i = 0; i < 3; ++i) {
      Fragment f;
      ASSERT_TRUE(channel.Take(&f, std::chrono::seconds(5))) << version << " " << i;
      EXPECT_EQ(f.policy_version, version);
    }
    Fragment extra;
    EXPECT_FALSE(channel.Take(&extra, std::chrono::milliseconds(300)))
        << "a fourth fragment on version " << version;
    EXPECT_EQ(actor.waits(), version + 1);
    if (version > 0) continue;
    published = std::chrono::steady_clock::now();
    PublishVersion(&channel, *snapshot, 1);
  }
  // No version 2: the actor goes on with version 1 once its wait has timed out.
  Fragment late;
  ASSERT_TRUE(channel.Take(&late, std::chrono::seconds(5)));
  EXPECT_EQ(late.policy_version, 1);
  EXPECT_GE(std::chrono::steady_clock::now() - published, Actor::kStallWait);
}

// Replays the fragments' observations through a policy with the same weights, resetting at
// the dones: the stored state of every sequence is the replayed state at its first step.
TEST(Actor, RecurrentFragmentsCarryTheStateEnteringEachSequence) {
  const TrainConfig config = RecurrentConfig();
  const int worlds = 3, length = 7, obs = testing::CueEnv::kObs;
  Rng init(11);
  GaussianPolicy reference(obs, 1, config.network(), &init);
  auto snapshot = std::make_shared<PolicySnapshot>();
  nn::ParameterSet params;
  reference.Register(&params);
  snapshot->weights.resize(params.size());
  for (float& w : snapshot->weights) w = static_cast<float>(0.5 * init.Normal());
  ASSERT_TRUE(reference.Load(*snapshot));

  InProcessChannel channel(4);
  channel.PublishPolicy(snapshot);
  Actor actor(std::make_unique<testing::CueEnv>(worlds, length, 3), config, 42, 9, &channel);
  std::vector<Fragment> fragments(3);
  {
    ActorThread running(&actor, &channel);
    for (int i = 0; i < 3; ++i) {
      while (!channel.Take(&fragments[i], std::chrono::milliseconds(100))) {
      }
      PublishVersion(&channel, *snapshot, i + 1);
    }
  }

  const int seq = 4, state = 2 * 6;
  reference.ResetState(worlds);
  std::vector<float> a(worlds), lp(worlds), want(static_cast<size_t>(worlds) * state);
  Rng rng(1);
  int dones = 0;
  for (const Fragment& f : fragments) {
    ASSERT_EQ(f.steps, 20);
    ASSERT_EQ(f.initial_state.size(), static_cast<size_t>(f.steps / seq) * worlds * state);
    for (int step = 0; step < f.steps; ++step) {
      if (step % seq == 0) {
        reference.CopyState(want);
        for (size_t k = 0; k < want.size(); ++k)
          ASSERT_NEAR(f.initial_state[(step / seq) * want.size() + k], want[k], 1e-5)
              << "fragment " << f.sequence << " step " << step;
      }
      reference.Act(std::span<const float>(&f.obs[static_cast<size_t>(step) * worlds * obs],
                                           static_cast<size_t>(worlds) * obs),
                    worlds, &rng, true, a, lp);
      for (int w = 0; w < worlds; ++w)
        if (f.dones[static_cast<size_t>(step) * worlds + w]) reference.ResetRows(w, 1), ++dones;
    }
  }
  EXPECT_EQ(dones, worlds * (60 / length));  // episodes ended inside sequences, and were reset
}

}  // namespace
}  // namespace swarm
