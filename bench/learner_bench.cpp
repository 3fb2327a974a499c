// learner_bench: the real trainers' update throughput on synthetic fragments (the update
// cost does not depend on what the data means): PPO samples/s per epoch at batch 1024,
// buffer 10240, 2 epochs, for the paper's 2 x 64 and Table 8's 3 x 128 networks; SAC
// gradient updates/s at batch 256 for 2 x 64. Single-threaded. nn_bench reports the same
// networks' GEMM rates against the FMA peak.
#include <chrono>
#include <cstdio>
#include <memory>

#include "common/rng.h"
#include "learner/trainer.h"

namespace {

swarm::Fragment Synthetic(int steps, int agents, int obs, uint64_t seed) {
  swarm::Rng rng(seed);
  swarm::Fragment f;
  f.steps = steps, f.agents = agents, f.obs_size = obs, f.act_size = 3;
  f.obs.resize(static_cast<size_t>(steps + 1) * agents * obs);
  for (float& x : f.obs) x = static_cast<float>(rng.Normal());
  f.actions.resize(static_cast<size_t>(steps) * agents * 3);
  for (float& x : f.actions) x = static_cast<float>(rng.Uniform(-1, 1));
  f.logp.assign(static_cast<size_t>(steps) * agents, -2.5f);
  f.rewards.resize(static_cast<size_t>(steps) * agents);
  for (float& x : f.rewards) x = static_cast<float>(rng.Uniform(0, 2));
  f.dones.assign(static_cast<size_t>(steps) * agents, 0);
  return f;
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

int main() {
  const int obs = 121;
  std::printf("learner_bench: single thread, obs %d, act 3\n", obs);
  for (const std::vector<int>& hidden :
       {std::vector<int>{64, 64}, std::vector<int>{128, 128, 128}}) {
    swarm::TrainConfig c;
    for (int h : hidden) c.mutable_network()->add_hidden(h);
    c.set_batch_size(1024);
    c.set_buffer_size(10240);
    const auto t = swarm::MakeTrainer(c, obs, 3, 1);
    const swarm::Fragment f = Synthetic(64, 160, obs, 2);  // 10240 samples
    t->Add(f);
    t->Update(0);  // warm-up
    double best = 1e30;
    for (int r = 0; r < 3; ++r) {
      t->Add(f);
      const auto start = std::chrono::steady_clock::now();
      t->Update(0.5);
      best = std::min(best, Seconds(start));
    }
    std::printf(
        "PPO %zux%d: %.0f samples/s per epoch (buffer 10240, batch 1024, 2 epochs; "
        "update %.1f ms)\n",
        hidden.size(), hidden[0], 2 * 10240 / best, best * 1e3);
  }
  {
    swarm::TrainConfig c;
    c.set_algorithm(swarm::SAC);
    c.mutable_network()->add_hidden(64);
    c.mutable_network()->add_hidden(64);
    c.mutable_network()->set_activation(swarm::RELU);
    c.set_batch_size(256);
    c.set_buffer_size(10240);
    c.mutable_sac()->set_steps_per_update(5);
    c.mutable_sac()->set_updates_per_step(1);
    const auto t = swarm::MakeTrainer(c, obs, 3, 1);
    t->Add(Synthetic(64, 160, obs, 3));  // fills the replay, owes 2048 updates
    const auto start = std::chrono::steady_clock::now();
    t->Update(0);
    const double s = Seconds(start);
    std::printf("SAC 2x64: %.0f gradient updates/s at batch 256 (2048 updates in %.2f s)\n",
                2048 / s, s);
  }
  return 0;
}
