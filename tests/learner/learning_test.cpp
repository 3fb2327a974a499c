// Learning tests: each algorithm, trained in one process (learner + actor threads) on the
// small formation scenario, must lift the mean cumulative reward well above a random
// policy's. Thresholds come from measured runs (docs/results.md), with margin.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <numeric>
#include <vector>

#include "common/rng.h"
#include "learner/config.h"
#include "tests/common/cue_env.h"
#include "tests/learner/train_local.h"
#include "tools/controller.h"
#include "world/metrics.h"
#include "world/scenario.h"
#include "world/world.h"

namespace swarm {
namespace {

Scenario Small() {
  return LoadScenario(std::string(SWARM_SOURCE_DIR) + "/scenarios/learn_formation.pbtxt");
}

// Mean per-agent episode return of uniformly random actions in [-1, 1]^3.
double RandomPolicyReturn(const Scenario& s, int episodes) {
  World w(s, 99);
  Rng rng(5);
  const int n = w.num_agents();
  std::vector<float> a(3 * n), obs(static_cast<size_t>(n) * w.obs_size()), r(n);
  double total = 0;
  for (int e = 0; e < episodes; ++e) {
    w.Reset();
    bool done = false;
    double sum = 0;
    while (!done) {
      for (float& x : a) x = static_cast<float>(rng.Uniform(-1, 1));
      done = w.Step(a, obs, r);
      sum += std::accumulate(r.begin(), r.end(), 0.0) / n;
    }
    total += sum;
  }
  return total / episodes;
}

double LastMcr(const LearnerResult& r, int last) {
  double sum = 0;
  int count = 0;
  for (int i = static_cast<int>(r.mcr.size()) - 1; i >= 0 && count < last; --i)
    if (std::isfinite(r.mcr[i])) sum += r.mcr[i], ++count;
  return count ? sum / count : std::nan("");
}

LearnerResult Train(const std::string& config_file, int64_t steps) {
  TrainConfig c = LoadTrainConfig(std::string(SWARM_SOURCE_DIR) + "/configs/" + config_file);
  c.set_envs_per_actor(4);
  c.set_buffer_size(6 * 4 * 2 * 64);  // 2 actors x 4 worlds x 6 agents x 64 steps
  c.set_batch_size(512);
  c.set_time_horizon(64);
  c.set_learning_rate(0.003f);
  c.set_synchronous(true);  // reproducible: the same data and updates on every run
  c.mutable_ppo()->set_epochs(4);
  c.mutable_ppo()->set_lambda(0.95f);
  testing::LocalRun o;
  o.actors = 2;
  o.steps = steps;
  return testing::TrainLocal(c, Small(), o);
}

// Synchronous runs are reproducible. Measured (docs/results.md): random 254.2; after 1.5M
// agent-steps PPO 287.1 and TPPO 303.1 (asynchronous runs: PPO 296-300, TPPO 284-286).
// The bar is random + 25, about 10%.
constexpr double kMargin = 25.0;
// Agent-steps of the detour test (learn_detour, docs/results.md).
constexpr int64_t kDetourSteps = 6000000;
// The cue-recall task: agent-steps, and the bars (see TrainCue).
constexpr int64_t kCueSteps = 400000;
constexpr double kCueFeedForwardBar = 2.0, kCueLstmBar = 13.0;
// The same task with SAC (see TrainCueSac).
constexpr int64_t kCueSacSteps = 200000;
constexpr double kCueSacFeedForwardBar = 2.5, kCueSacLstmBar = 11.0;

// Trains with `config_file` and checks the last MCR against a random policy's.
void ExpectBeatsRandom(const char* name, const std::string& config_file) {
  const double random = RandomPolicyReturn(Small(), 10);
  const LearnerResult r = Train(config_file, 1500000);
  ASSERT_TRUE(r.ok) << r.error;
  const double learned = LastMcr(r, 5);
  std::printf("%s: random %.1f, learned %.1f after %lld steps\n", name, random, learned,
              static_cast<long long>(r.steps));
  EXPECT_GT(learned, random + kMargin);
}

TEST(Learning, PpoBeatsRandom) { ExpectBeatsRandom("PPO", "ppo.pbtxt"); }

TEST(Learning, TppoBeatsRandom) { ExpectBeatsRandom("TPPO", "tppo.pbtxt"); }

// Trains `config` (synchronous, 2 actor threads) on the scenario file for `steps`
// agent-steps, then flies the last checkpoint on the evaluation `seeds` as swarm_sim
// --policy does (Controller, deterministic actions): one episode each.
std::vector<EpisodeResult> TrainAndFly(const std::string& scenario_file, TrainConfig c,
                                       int64_t steps, std::initializer_list<uint64_t> seeds) {
  const Scenario s = LoadScenario(std::string(SWARM_SOURCE_DIR) + "/scenarios/" + scenario_file);
  c.set_synchronous(true);  // reproducible
  const auto dir = std::filesystem::temp_directory_path() /
                   ("swarm_learning_" + s.name() + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  testing::LocalRun o;
  o.actors = 2;
  o.steps = steps;
  o.run_dir = dir.string();
  const LearnerResult r = testing::TrainLocal(c, s, o);
  std::vector<EpisodeResult> out;
  EXPECT_TRUE(r.ok) << r.error;
  if (!r.ok) return out;
  const CheckpointPolicy policy = ReadCheckpointPolicy(r.checkpoint);
  std::filesystem::remove_all(dir);
  for (const uint64_t seed : seeds) {
    World w(s, seed);
    Controller controller(&policy, w);
    out.push_back(PlayEpisode(&w, &controller, 0));
    const EpisodeResult& e = out.back();
    std::printf(
        "%s seed %llu: surround %.2f, too close %.2f, too far %.2f, from step %d, obstacle "
        "collisions per agent %.3f, exits %d\n",
        s.name().c_str(), static_cast<unsigned long long>(seed), e.surround_fraction,
        e.too_close_fraction, e.too_far_fraction, e.first_surround_step,
        e.obstacle_collisions_per_agent, static_cast<int>(e.exits));
  }
  return out;
}

// configs/ppo_fast.pbtxt on exp1a_formation with its observations normalised: after 2M
// agent-steps the swarm surrounds its target (at least 0.8 of it in [D_s, D_c], as
// EpisodeMetrics' first_surround_step counts a surrounding swarm) on unseen seeds.
// Measured (docs/results.md, "Short runs"): 0.97-1.00 asynchronously; this synchronous run
// in the test's output. (Raw observations, ppo_fast's default, need about 5M here.)
TEST(Learning, PpoFastSurroundsOnExp1aIn2MSteps) {
  TrainConfig c = LoadTrainConfig(std::string(SWARM_SOURCE_DIR) + "/configs/ppo_fast.pbtxt");
  c.set_normalize_observations(true);
  for (const EpisodeResult& e : TrainAndFly("exp1a_formation.pbtxt", c, 2000000, {101, 102}))
    EXPECT_GE(e.surround_fraction, 0.8);
}

// The default of ./swarm train on learn_detour: the swarm must go round the wall (geodesic
// P), through the gap at its end, without touching it, and surround the target behind it on
// unseen seeds. Measured in docs/results.md ("Learning tests (CI)"), with the deliberate
// faults that make it fail.
TEST(Learning, PpoFastGoesRoundTheWallOnLearnDetour) {
  const TrainConfig c = LoadTrainConfig(std::string(SWARM_SOURCE_DIR) + "/configs/ppo_fast.pbtxt");
  for (const EpisodeResult& e : TrainAndFly("learn_detour.pbtxt", c, kDetourSteps, {101, 102})) {
    EXPECT_GE(e.surround_fraction, 0.8);
    EXPECT_LE(e.obstacle_collisions_per_agent, 0.1);
  }
}

TEST(Learning, SacBeatsRandom) {
  const double random = RandomPolicyReturn(Small(), 10);
  TrainConfig c = LoadTrainConfig(std::string(SWARM_SOURCE_DIR) + "/configs/sac.pbtxt");
  c.set_envs_per_actor(4);
  c.set_time_horizon(64);
  c.set_buffer_size(50000);                   // replay capacity
  c.mutable_sac()->set_steps_per_update(12);  // one gradient step per world step
  c.mutable_sac()->set_updates_per_step(1);
  c.mutable_sac()->set_save_replay_buffer(false);
  c.set_learning_rate(0.001f);
  c.set_schedule(CONSTANT);
  c.set_synchronous(true);
  testing::LocalRun o;
  o.actors = 2;
  o.steps = 400000;
  const LearnerResult r = testing::TrainLocal(c, Small(), o);
  ASSERT_TRUE(r.ok) << r.error;
  const double learned = LastMcr(r, 5);
  std::printf("SAC: random %.1f, learned %.1f after %lld steps\n", random, learned,
              static_cast<long long>(r.steps));
  EXPECT_GT(learned, random + kMargin);
}

// Memory: the LSTM policy (configs/ppo.pbtxt's PPO with a 32-unit LSTM, 4-step sequences)
// learns the cue-recall task of tests/common/cue_env.h with 16-step episodes: three
// sequences in four start after the cue and learn only through the initial state the actor
// stored. Measured (synchronous, reproducible): LSTM 15.65 of 16; the same with zero
// initial states in training 9.42; feed-forward 0.77 (it cannot pass about 1).
LearnerResult TrainCue(bool lstm) {
  TrainConfig c = LoadTrainConfig(std::string(SWARM_SOURCE_DIR) + "/configs/ppo.pbtxt");
  c.mutable_network()->clear_hidden();
  c.mutable_network()->add_hidden(32);
  if (lstm) {
    c.mutable_network()->set_lstm_size(32);
    c.mutable_network()->set_sequence_length(4);
  } else {
    c.mutable_network()->add_hidden(32);
  }
  c.set_time_horizon(64);
  c.set_buffer_size(2 * 16 * 64);  // 2 actors x 16 worlds x 64 steps
  c.set_batch_size(512);
  c.set_learning_rate(0.003f);
  c.set_synchronous(true);
  c.mutable_ppo()->set_epochs(4);
  testing::LocalRun o;
  o.actors = 2;
  o.steps = kCueSteps;
  o.make_env = [](uint64_t seed) { return std::make_unique<testing::CueEnv>(16, 16, seed); };
  return testing::TrainLocal(c, Small(), o);
}

TEST(Learning, LstmRemembersWhatFeedForwardCannot) {
  const LearnerResult ff = TrainCue(false), rnn = TrainCue(true);
  ASSERT_TRUE(ff.ok) << ff.error;
  ASSERT_TRUE(rnn.ok) << rnn.error;
  const double ff_mcr = LastMcr(ff, 5), rnn_mcr = LastMcr(rnn, 5);
  std::printf(
      "cue recall, 16-step episodes (best 16): feed-forward %.2f, LSTM %.2f after %lld "
      "steps\n",
      ff_mcr, rnn_mcr, static_cast<long long>(rnn.steps));
  EXPECT_LT(ff_mcr, kCueFeedForwardBar);
  EXPECT_GT(rnn_mcr, kCueLstmBar);
}

// Memory with SAC: recurrent SAC (configs/csac.pbtxt with 32 + LSTM 32) against
// feed-forward SAC (configs/sac.pbtxt with 2 x 32) on the cue-recall task, through the real
// actor threads and learner, synchronous (reproducible), one gradient step per world step.
// The replay buffer holds 2-step sequences: seven in eight start after the cue and learn it
// only through the state the actor stored. Measured: LSTM 13.71 of 16 (13.71-13.76 with the
// learning rate at 0.0008 or 0.0012, batch 128, half the warm-up, or 24 agent-steps per
// gradient step); the same with zero initial states in training 2.37 (2.4-6.1 over those
// variations); feed-forward 0.99 (0.71-1.30). About 4 s each.
LearnerResult TrainCueSac(bool lstm) {
  TrainConfig c = LoadTrainConfig(std::string(SWARM_SOURCE_DIR) + "/configs/" +
                                  (lstm ? "csac.pbtxt" : "sac.pbtxt"));
  c.mutable_network()->clear_hidden();
  c.mutable_network()->add_hidden(32);
  if (lstm) {
    c.mutable_network()->set_lstm_size(32);
    c.mutable_network()->set_sequence_length(2);
  } else {
    c.mutable_network()->add_hidden(32);
  }
  c.set_time_horizon(64);
  c.set_buffer_size(20000);  // replay capacity
  c.set_batch_size(256);
  c.set_learning_rate(0.001f);
  c.set_schedule(CONSTANT);
  c.set_synchronous(true);
  c.mutable_sac()->set_steps_per_update(32);  // 2 actors x 16 worlds: one step per world step
  c.mutable_sac()->set_updates_per_step(1);
  c.mutable_sac()->set_buffer_init_steps(2048);
  c.mutable_sac()->set_save_replay_buffer(false);
  testing::LocalRun o;
  o.actors = 2;
  o.steps = kCueSacSteps;
  o.make_env = [](uint64_t seed) { return std::make_unique<testing::CueEnv>(16, 16, seed); };
  return testing::TrainLocal(c, Small(), o);
}

TEST(Learning, RecurrentSacRemembersWhatFeedForwardSacCannot) {
  const LearnerResult ff = TrainCueSac(false), rnn = TrainCueSac(true);
  ASSERT_TRUE(ff.ok) << ff.error;
  ASSERT_TRUE(rnn.ok) << rnn.error;
  const double ff_mcr = LastMcr(ff, 5), rnn_mcr = LastMcr(rnn, 5);
  std::printf(
      "cue recall with SAC, 16-step episodes (best 16): feed-forward %.2f, LSTM %.2f after "
      "%lld steps\n",
      ff_mcr, rnn_mcr, static_cast<long long>(rnn.steps));
  EXPECT_LT(ff_mcr, kCueSacFeedForwardBar);
  EXPECT_GT(rnn_mcr, kCueSacLstmBar);
}

}  // namespace
}  // namespace swarm
