// The DDS channel in one process over the built-in loopback configuration: fragments cut
// into parts and put together again, RunSpec, weights and trajectories across, runs in
// other partitions unseen, and a foreign writer's progress kept in range.
#include "common/dds/channel.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <thread>

#include "common/dds/dds.h"
#include "common/policy.h"
#include "idl/swarm.h"

namespace swarm {
namespace {

// A fragment of 5 agents, 4 steps, obs 3, act 2, two sequences of 2 steps with 4 floats of
// state; agent 1 and 3 end an episode at step 2.
Fragment Sample() {
  Fragment f;
  f.actor = 77;
  f.sequence = 9;
  f.policy_version = 4;
  f.steps = 4, f.agents = 5, f.obs_size = 3, f.act_size = 2;
  auto fill = [](std::vector<float>* v, size_t n, float base) {
    v->resize(n);
    for (size_t i = 0; i < n; ++i) (*v)[i] = base + static_cast<float>(i);
  };
  fill(&f.obs, 5 * 5 * 3, 0);
  fill(&f.actions, 4 * 5 * 2, 1000);
  fill(&f.logp, 4 * 5, 2000);
  fill(&f.rewards, 4 * 5, 3000);
  f.dones.assign(20, 0);
  f.dones[2 * 5 + 1] = f.dones[2 * 5 + 3] = 1;
  fill(&f.final_obs, 2 * 3, 4000);
  f.episode_returns = {1.5f, 2.5f};
  fill(&f.initial_state, 2 * 5 * 4, 5000);
  return f;
}

TEST(SplitFragment, PartsPutTogetherGiveTheFragmentBack) {
  const Fragment f = Sample();
  // About 2 agents per part: 3 parts.
  const std::vector<Fragment> parts = SplitFragment(f, 2 * 4 * ((5 * 3) + 4 * 4 + 2 * 4) + 20, 4);
  ASSERT_EQ(parts.size(), 3u);
  Fragment back;
  back.obs.assign(f.obs.size(), 0);
  back.actions.assign(f.actions.size(), 0);
  back.initial_state.assign(f.initial_state.size(), 0);
  int agent = 0;
  std::vector<float> finals;
  for (const Fragment& p : parts) {
    EXPECT_EQ(p.parts, 3u);
    EXPECT_EQ(p.steps, 4);
    EXPECT_EQ(p.episode_returns.empty(), p.part != 0);
    for (int t = 0; t <= 4; ++t)
      for (int a = 0; a < p.agents; ++a)
        for (int k = 0; k < 3; ++k)
          back.obs[(t * 5 + agent + a) * 3 + k] = p.obs[(t * p.agents + a) * 3 + k];
    for (int t = 0; t < 4; ++t)
      for (int a = 0; a < p.agents; ++a) {
        for (int k = 0; k < 2; ++k)
          back.actions[(t * 5 + agent + a) * 2 + k] = p.actions[(t * p.agents + a) * 2 + k];
        EXPECT_EQ(p.rewards[t * p.agents + a], f.rewards[t * 5 + agent + a]);
        EXPECT_EQ(p.dones[t * p.agents + a], f.dones[t * 5 + agent + a]);
      }
    for (int c = 0; c < 2; ++c)
      for (int a = 0; a < p.agents; ++a)
        for (int k = 0; k < 4; ++k)
          back.initial_state[(c * 5 + agent + a) * 4 + k] =
              p.initial_state[(c * p.agents + a) * 4 + k];
    finals.insert(finals.end(), p.final_obs.begin(), p.final_obs.end());
    agent += p.agents;
  }
  EXPECT_EQ(agent, 5);
  EXPECT_EQ(back.obs, f.obs);
  EXPECT_EQ(back.actions, f.actions);
  EXPECT_EQ(back.initial_state, f.initial_state);
  EXPECT_EQ(finals, f.final_obs);  // agents 1 and 3 are in parts 0 and 1, in order
  const std::vector<Fragment> whole = SplitFragment(f, 1 << 20, 4);
  ASSERT_EQ(whole.size(), 1u);
  EXPECT_EQ(whole[0].obs, f.obs);
}

RunSpec Spec(const std::string& run) {
  RunSpec s;
  s.run_id = run;
  s.learner = 5;
  s.obs_size = 3;
  s.act_size = 2;
  s.scenario.set_name("tiny");
  s.config.mutable_network()->add_hidden(8);
  s.config.mutable_network()->set_lstm_size(2);  // 4 floats of state per agent
  return s;
}

// Good weights for Spec(run) at `version`.
PolicySnapshot Weights(const std::string& run, int64_t version) {
  PolicySnapshot p;
  p.version = version;
  p.weights.assign(GaussianPolicy::CountWeights(Spec(run)), 0.1f);
  p.obs_mean = {0, 0, 0};
  p.obs_inv_std = {1, 1, 1};
  return p;
}

TEST(DdsChannel, RunSpecWeightsAndTrajectoriesCross) {
  unsetenv("CYCLONEDDS_URI");
  unsetenv("SWARM_SECURITY");
  const std::string run = "transport-test-" + std::to_string(::getpid());
  DdsLearnerChannel learner(Spec(run));
  EXPECT_TRUE(learner.loopback_default());
  auto policy = std::make_shared<PolicySnapshot>();
  policy->version = 3;
  policy->weights.assign(GaussianPolicy::CountWeights(Spec(run)), 0.25f);
  policy->obs_mean = {0.5f, 0, 1};
  policy->obs_inv_std = {2, 1, 1};
  policy->fragment_samples = 777;
  policy->progress = 0.25f;
  learner.PublishPolicy(policy);
  // The actor starts after both were published: transient-local gives it the latest.
  DdsActorChannel actor(run, 4242);
  std::atomic<bool> stop{false};
  RunSpec got;
  ASSERT_TRUE(actor.WaitRunSpec(&got, stop));
  EXPECT_EQ(got.scenario.name(), "tiny");
  EXPECT_EQ(got.obs_size, 3);
  EXPECT_EQ(got.config.network().lstm_size(), 2);
  const auto w = actor.WaitPolicy(3);
  ASSERT_TRUE(w);
  EXPECT_EQ(w->weights, policy->weights);
  EXPECT_EQ(w->obs_inv_std, policy->obs_inv_std);
  EXPECT_EQ(w->fragment_samples, 777);
  EXPECT_FLOAT_EQ(w->progress, 0.25f);
  // A fragment crosses whole, numbered by the channel.
  const Fragment big = Sample();
  ASSERT_TRUE(actor.Publish(big));
  Fragment in;
  ASSERT_TRUE(learner.Take(&in, std::chrono::seconds(5)));
  EXPECT_EQ(in.actor, 4242u);
  EXPECT_EQ(in.sequence, 0u);
  EXPECT_EQ(in.policy_version, 4);
  EXPECT_EQ(in.obs, big.obs);
  EXPECT_EQ(in.dones, big.dones);
  EXPECT_EQ(in.final_obs, big.final_obs);
  EXPECT_EQ(in.initial_state, big.initial_state);
  EXPECT_EQ(in.episode_returns, big.episode_returns);
  // Heartbeats reach the learner.
  ActorStatus beat;
  beat.steps = 123;
  for (int i = 0; i < 50 && learner.Actors().empty(); ++i) {
    actor.Heartbeat(beat);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const std::vector<ActorStatus> live = learner.Actors();
  ASSERT_EQ(live.size(), 1u);
  EXPECT_EQ(live[0].actor, 4242u);
  EXPECT_EQ(live[0].steps, 123u);
}

TEST(DdsChannel, AnotherRunsPartitionIsNotSeen) {
  unsetenv("CYCLONEDDS_URI");
  unsetenv("SWARM_SECURITY");
  const std::string run = "partition-test-" + std::to_string(::getpid());
  DdsLearnerChannel learner(Spec(run + "-a"));
  DdsActorChannel actor(run + "-b", 99);
  std::atomic<bool> stop{false};
  std::thread timer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    stop = true;
  });
  RunSpec got;
  EXPECT_FALSE(actor.WaitRunSpec(&got, stop));  // run a's spec never reaches run b
  timer.join();
  EXPECT_FALSE(actor.LearnerPresent());
}

// A progress outside 0-1 or NaN: the actor reads a progress in range (0 for NaN), never the
// value as sent.
TEST(DdsChannel, AProgressOutOfRangeIsClampedToZeroToOne) {
  unsetenv("CYCLONEDDS_URI");
  unsetenv("SWARM_SECURITY");
  const std::string run = "progress-test-" + std::to_string(::getpid());
  DdsLearnerChannel learner(Spec(run));
  DdsActorChannel actor(run, 77);
  const float sent[] = {std::nanf(""), 5.0f, -2.0f, 0.5f};
  const float want[] = {0.0f, 1.0f, 0.0f, 0.5f};
  for (int i = 0; i < 4; ++i) {
    auto p = std::make_shared<PolicySnapshot>(Weights(run, i + 1));
    p->progress = sent[i];
    learner.PublishPolicy(p);
    const auto got = actor.WaitPolicy(i + 1, std::chrono::seconds(5));
    ASSERT_TRUE(got) << "version " << i + 1;
    EXPECT_EQ(got->version, i + 1);
    EXPECT_FLOAT_EQ(got->progress, want[i]) << "sent " << sent[i];
  }
}

// Waits until `actor` has refused `n` samples for `why`, 5 s at most.
int64_t WaitRefused(DdsActorChannel* actor, const std::string& why, int64_t n) {
  for (int i = 0; i < 250; ++i) {
    actor->LatestPolicy();
    if (actor->Refused()[why] >= n) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return actor->Refused()[why];
}

// Weights from the learner itself that an actor must not act on: each refused and counted by
// reason, the policy it has kept.
TEST(DdsChannel, TheActorRefusesBadWeightsFromTheLearner) {
  unsetenv("CYCLONEDDS_URI");
  unsetenv("SWARM_SECURITY");
  const std::string run = "refuse-test-" + std::to_string(::getpid());
  DdsLearnerChannel learner(Spec(run));
  DdsActorChannel actor(run, 78);
  std::atomic<bool> stop{false};
  RunSpec got;
  ASSERT_TRUE(actor.WaitRunSpec(&got, stop));
  learner.PublishPolicy(std::make_shared<PolicySnapshot>(Weights(run, 5)));
  ASSERT_TRUE(actor.WaitPolicy(5, std::chrono::seconds(5)));
  auto bad = [&](const char* why, auto change, int64_t version = 6) {
    PolicySnapshot p = Weights(run, version);
    change(&p);
    const int64_t before = actor.Refused()[why];
    learner.PublishPolicy(std::make_shared<PolicySnapshot>(p));
    EXPECT_EQ(WaitRefused(&actor, why, before + 1), before + 1) << why;
    EXPECT_EQ(actor.LatestPolicy()->version, 5) << why;
  };
  bad("weights-size", [](PolicySnapshot* p) { p->weights.pop_back(); });
  bad("normaliser-size", [](PolicySnapshot* p) { p->obs_mean.pop_back(); });
  bad("non-finite", [](PolicySnapshot* p) { p->weights[3] = std::nanf(""); });
  bad("absurd", [](PolicySnapshot* p) { p->weights[0] = 1e9f; });
  bad("absurd", [](PolicySnapshot* p) { p->obs_inv_std[1] = 0; });
  bad(
      "version-back", [](PolicySnapshot*) {}, 4);
  EXPECT_EQ(actor.Refused()["absurd"], 2);
  // A good next version is taken.
  learner.PublishPolicy(std::make_shared<PolicySnapshot>(Weights(run, 6)));
  const auto next = actor.WaitPolicy(6, std::chrono::seconds(5));
  ASSERT_TRUE(next);
  EXPECT_EQ(next->version, 6);
}

// A participant that is not the learner: its weights and its RunSpec are refused while the
// learner is alive; once the learner is gone, its RunSpec is taken for a restarted learner's.
TEST(DdsChannel, WeightsAndRunSpecsFromAnotherParticipantWaitForTheLearnerToGo) {
  unsetenv("CYCLONEDDS_URI");
  unsetenv("SWARM_SECURITY");
  const std::string run = "foreign-test-" + std::to_string(::getpid());
  auto learner = std::make_unique<DdsLearnerChannel>(Spec(run));
  learner->PublishPolicy(std::make_shared<PolicySnapshot>(Weights(run, 9)));
  DdsActorChannel actor(run, 79);
  ASSERT_TRUE(actor.WaitPolicy(9, std::chrono::seconds(5)));
  // Plausible weights with a higher version from a bare writer: never acted on.
  dds::Participant p;
  const dds::Endpoint w = dds::MakeWriter(p, &swarm_wire_PolicyWeights_desc, "swarm_PolicyWeights",
                                          PartitionOf(run), dds::TopicQos::kLatest);
  std::vector<float> weights(GaussianPolicy::CountWeights(Spec(run)), 0.5f);
  swarm_wire_PolicyWeights m{};
  m.run_id = const_cast<char*>(run.c_str());
  m.version = 1000;
  m.weights = {static_cast<uint32_t>(weights.size()), static_cast<uint32_t>(weights.size()),
               weights.data(), false};
  dds::Check(dds_write(w.entity.get(), &m), "dds_write");
  EXPECT_EQ(WaitRefused(&actor, "not-learner", 1), 1);
  EXPECT_EQ(actor.LatestPolicy()->version, 9);
  // A second learner of the same run while the first is alive: refused.
  RunSpec other = Spec(run);
  other.learner = 6;
  auto second = std::make_unique<DdsLearnerChannel>(other);
  second->PublishPolicy(std::make_shared<PolicySnapshot>(Weights(run, 2)));
  EXPECT_EQ(WaitRefused(&actor, "foreign-runspec", 1), 1);
  EXPECT_EQ(actor.LatestPolicy()->version, 9);
  // The first learner goes: the second one's RunSpec and its weights (version 2, lower) are
  // taken as a restarted learner's.
  learner.reset();
  const auto next = actor.WaitPolicy(10, std::chrono::seconds(5));
  ASSERT_TRUE(next);
  EXPECT_EQ(next->version, 2);
  // The second learner's weights, refused while the first was alive, waited.
  EXPECT_EQ(actor.Refused()["not-learner"], 2);
}

// A second learner whose RunSpec could not drive this actor (another scenario): refused at
// once, and never followed, not even once the first learner is gone.
TEST(DdsChannel, ARunSpecOfAnotherScenarioIsNeverFollowed) {
  unsetenv("CYCLONEDDS_URI");
  unsetenv("SWARM_SECURITY");
  const std::string run = "mismatch-test-" + std::to_string(::getpid());
  auto learner = std::make_unique<DdsLearnerChannel>(Spec(run));
  learner->PublishPolicy(std::make_shared<PolicySnapshot>(Weights(run, 4)));
  DdsActorChannel actor(run, 80);
  ASSERT_TRUE(actor.WaitPolicy(4, std::chrono::seconds(5)));
  RunSpec other = Spec(run);
  other.learner = 7;
  other.scenario.set_name("another");
  DdsLearnerChannel second(other);
  second.PublishPolicy(std::make_shared<PolicySnapshot>(Weights(run, 1)));
  EXPECT_EQ(WaitRefused(&actor, "runspec-mismatch", 1), 1);
  learner.reset();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(actor.LatestPolicy()->version, 4);
  EXPECT_EQ(actor.Refused()["runspec-mismatch"], 1);  // counted once, not on every poll
}

}  // namespace
}  // namespace swarm
