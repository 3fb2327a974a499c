#include "actor/local_actors.h"

#include "common/rng.h"
#include "world/scenario.h"

namespace swarm {

LocalActors::LocalActors(const Scenario& scenario, const TrainConfig& config, int count,
                         MakeEnv make_env)
    : scenario_(scenario),
      config_(config),
      count_(count),
      make_env_(std::move(make_env)),
      channel_(static_cast<size_t>(count)) {
  obs_size_ = ObservationSize(scenario);
  if (make_env_) {
    const std::unique_ptr<VectorEnv> probe = make_env_(0);
    obs_size_ = probe->obs_size(), act_size_ = probe->act_size();
  }
}

void LocalActors::Start(int64_t steps) {
  Rng ids(config_.seed() * 7919 + 17);
  for (int i = 0; i < count_; ++i) {
    const uint64_t incarnation = ids.Next();
    const uint64_t seed = config_.seed() * 1000003ULL + i * 7877ULL + steps;
    actors_.push_back(
        make_env_ ? std::make_unique<Actor>(make_env_(seed), config_, incarnation, seed, &channel_)
                  : std::make_unique<Actor>(scenario_, config_, incarnation, seed, &channel_));
  }
  for (auto& a : actors_) threads_.emplace_back([&a, this] { a->Run(stop_); });
}

void LocalActors::Stop() {
  stop_ = true;
  channel_.Close();
  for (auto& t : threads_) t.join();
  threads_.clear();
}

}  // namespace swarm
