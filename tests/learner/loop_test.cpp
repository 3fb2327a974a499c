// The learner's loop against the in-process channel and a fake trainer: what it takes, what it
// rejects, when it updates and publishes, and what it leaves in the run directory.
#include "learner/loop.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "common/in_process_channel.h"
#include "tests/common/log_capture.h"
#include "tests/learner/fragments.h"

namespace swarm {
namespace {

constexpr int kObs = 2, kAgents = 2, kSteps = 5, kBuffer = 20;

// Updates once `kBuffer` samples are in; remembers what it was given.
class FakeTrainer : public Trainer {
 public:
  void Add(const Fragment& f) override {
    samples_ += f.steps * f.agents;
    added.push_back(f.actor);
  }
  bool Ready() const override { return samples_ >= kBuffer; }
  UpdateStats Update(double progress) override {
    progress_.push_back(progress);
    samples_ = 0;
    ++version_;
    UpdateStats s;
    s.entropy = 1.5f;
    return s;
  }
  int64_t version() const override { return version_; }
  int64_t updates() const override { return version_; }
  std::shared_ptr<PolicySnapshot> Snapshot() const override {
    auto s = std::make_shared<PolicySnapshot>();
    s->version = version_;
    s->weights = {static_cast<float>(version_)};
    return s;
  }
  void SaveState(CheckpointState* st) const override {
    st->set_updates(version_);
    st->set_policy_version(version_);
    st->add_weights(static_cast<float>(version_));
  }
  bool LoadState(const CheckpointState& st) override {
    version_ = st.policy_version();
    return true;
  }
  std::vector<float> Weights() const override { return {static_cast<float>(version_)}; }

  std::vector<uint64_t> added;
  std::vector<double> progress_;

 private:
  int64_t samples_ = 0, version_ = 0;
};

// One fragment whose agents' episodes both end at its last step.
Fragment Make(uint64_t actor, uint64_t sequence, int64_t version) {
  Fragment f = testing::ValidFragment(kSteps, kAgents, kObs, kActionSize, actor, version);
  f.sequence = sequence;
  f.dones[f.dones.size() - 1] = f.dones[f.dones.size() - 2] = 1;
  f.final_obs.assign(2 * kObs, 0.0f);
  f.episode_returns = {static_cast<float>(sequence)};
  return f;
}

// Actors as threads that publish a fragment for each new version (and, once, a bad one).
class FakeActors {
 public:
  FakeActors(InProcessChannel* channel, std::vector<uint64_t> ids, bool send_bad,
             int per_version = 2)
      : channel_(channel), ids_(std::move(ids)), send_bad_(send_bad), per_version_(per_version) {}
  void Start() {
    for (uint64_t id : ids_)
      threads_.emplace_back([this, id] {
        uint64_t sequence = 0;
        for (int64_t v = 0; !stop_; ++v) {
          const auto p = channel_->WaitPolicy(v);
          if (!p) return;
          {
            std::lock_guard<std::mutex> lock(mutex_);
            seen[p->version] = p->progress;
          }
          if (send_bad_ && v == 1) {
            Fragment bad = Make(id, sequence++, p->version);
            bad.rewards[0] = std::nanf("");
            if (!channel_->Publish(std::move(bad))) return;
          }
          for (int k = 0; k < per_version_; ++k)
            if (!channel_->Publish(Make(id, sequence++, p->version))) return;
        }
      });
  }
  void Stop() {
    stop_ = true;
    channel_->Close();
    for (auto& t : threads_) t.join();
    threads_.clear();
  }

 private:
  InProcessChannel* channel_;
  std::vector<uint64_t> ids_;
  bool send_bad_;
  int per_version_;
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
  std::mutex mutex_;

 public:
  std::map<int64_t, float> seen;  // each policy version an actor took: its progress
};

LearnerOptions Options(FakeActors* actors, int64_t steps, const std::string& dir) {
  LearnerOptions o;
  o.obs_size = kObs;
  o.steps = steps;
  o.run_dir = dir;
  o.on_start = [actors](int64_t) { actors->Start(); };
  o.on_stop = [actors] { actors->Stop(); };
  return o;
}

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(LearnerLoop, UpdatesOnceABufferIsInAndCountsWhatItRejects) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("loop_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  testing::LogCapture log;
  TrainConfig config;
  config.set_buffer_size(kBuffer);
  config.set_checkpoint_every(2);
  InProcessChannel channel(4);
  // Two fragments of 10 samples per version: one update each (kBuffer = 20).
  FakeActors actors(&channel, {7}, /*send_bad=*/true);
  FakeTrainer trainer;
  const LearnerResult r =
      RunLearner(config, Scenario(), &trainer, &channel, Options(&actors, 100, dir.string()));
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.steps, 100);
  EXPECT_EQ(r.updates, 5);  // 100 steps / 20 per update
  EXPECT_EQ(trainer.added.size(), 10u);
  ASSERT_EQ(trainer.progress_.size(), 5u);
  EXPECT_DOUBLE_EQ(trainer.progress_.back(), 1.0);
  EXPECT_EQ(r.episodes, 10);
  EXPECT_EQ(r.mcr.size(), 5u);
  const std::map<std::string, int64_t> want = {{"non-finite", 1}};
  EXPECT_EQ(r.rejected, want);
  EXPECT_EQ(log.Count(spdlog::level::warn, "non-finite"), 1);
  EXPECT_EQ(r.weights, std::vector<float>{5.0f});
  // Each policy carries the run's progress: 20 of the 100 agent-steps per version.
  ASSERT_FALSE(actors.seen.empty());
  for (const auto& [version, progress] : actors.seen)
    EXPECT_FLOAT_EQ(progress, 0.2f * static_cast<float>(version)) << "version " << version;
  // The run directory: a header and one row per update, the status, the checkpoints.
  const std::string csv = Slurp(dir / "metrics.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 6);
  const std::string status = Slurp(dir / "status.json");
  EXPECT_NE(status.find("\"updates\": 5"), std::string::npos) << status;
  EXPECT_NE(status.find("\"rejected\": {\"non-finite\": 1}"), std::string::npos) << status;
  EXPECT_TRUE(std::filesystem::exists(dir / "config.pbtxt"));
  EXPECT_EQ(r.checkpoint, (dir / "ckpt-000000005.pb").string());
  std::filesystem::remove_all(dir);
}

TEST(LearnerLoop, SynchronousWaitsForEveryActorAndAddsInActorOrder) {
  TrainConfig config;
  config.set_buffer_size(kBuffer);
  config.set_synchronous(true);
  InProcessChannel channel(8);
  FakeActors actors(&channel, {9, 3}, /*send_bad=*/false, /*per_version=*/1);
  FakeTrainer trainer;
  LearnerOptions o = Options(&actors, 80, "");
  o.sync_actors = 2;
  const LearnerResult r = RunLearner(config, Scenario(), &trainer, &channel, o);
  ASSERT_TRUE(r.ok) << r.error;
  // Each version: actor 3's fragment, then actor 9's, whichever came first; one update per
  // version of 2 x 10 samples.
  ASSERT_EQ(trainer.added.size(), 8u);
  for (size_t i = 0; i < trainer.added.size(); ++i)
    EXPECT_EQ(trainer.added[i], i % 2 == 0 ? 3u : 9u) << i;
  EXPECT_EQ(r.updates, 4);
}

TEST(LearnerLoop, AnActorWhoseHeartbeatStopsIsLoggedGone) {
  testing::LogCapture log;
  TrainConfig config;
  InProcessChannel channel(1);
  FakeTrainer trainer;
  std::atomic<bool> stop{false};
  LearnerOptions o;
  o.obs_size = kObs;
  o.steps = 1000;  // never reached: the test stops the loop
  o.heartbeats = true;
  o.stop = &stop;
  ActorStatus beat;
  beat.actor = 0x77;
  o.on_start = [&](int64_t) { channel.Heartbeat(beat); };  // one heartbeat, then silence
  std::thread watcher([&] {
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (log.Count(spdlog::level::warn, "gone") == 0 &&
           std::chrono::steady_clock::now() < give_up)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    stop = true;
  });
  const LearnerResult r = RunLearner(config, Scenario(), &trainer, &channel, o);
  watcher.join();
  EXPECT_TRUE(r.ok) << r.error;
  EXPECT_EQ(log.Count(spdlog::level::info, "actor 0000000000000077 joined (1 live)"), 1);
  EXPECT_EQ(
      log.Count(spdlog::level::warn, "actor 0000000000000077 gone (no heartbeat for 3s; 0 live)"),
      1);
}

TEST(LearnerLoop, ResumeWithoutACheckpointFailsClearlyAndTouchesNothing) {
  TrainConfig config;
  InProcessChannel channel(1);
  FakeActors actors(&channel, {1}, false);
  FakeTrainer trainer;
  const auto dir =
      std::filesystem::temp_directory_path() / ("loop_test_empty_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  LearnerOptions o = Options(&actors, 10, dir.string());
  o.resume = true;
  const LearnerResult r = RunLearner(config, Scenario(), &trainer, &channel, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("no checkpoint in " + dir.string()), std::string::npos) << r.error;
  // Nothing written: the run's own files stay as they were.
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace swarm
