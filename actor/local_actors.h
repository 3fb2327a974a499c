// Actor threads in the learner's process (swarm_learner --local-actors, tests): N Actors,
// each on its own thread, all publishing through one InProcessChannel.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include "actor/actor.h"
#include "common/env.h"
#include "common/in_process_channel.h"

namespace swarm {

class LocalActors {
 public:
  using MakeEnv = std::function<std::unique_ptr<VectorEnv>(uint64_t seed)>;
  // `count` actors of `scenario`'s worlds, or (tests) each stepping make_env(seed) instead.
  LocalActors(const Scenario& scenario, const TrainConfig& config, int count,
              MakeEnv make_env = nullptr);
  ~LocalActors() { Stop(); }
  LocalActors(const LocalActors&) = delete;
  LocalActors& operator=(const LocalActors&) = delete;

  // The learner's end of the channel the actors publish to.
  LearnerChannel* channel() { return &channel_; }
  int count() const { return count_; }
  int obs_size() const { return obs_size_; }
  int act_size() const { return act_size_; }

  // Builds the actors and starts their threads; `steps`, the run's step count so far, seeds
  // them (a resumed run does not replay the first worlds).
  void Start(int64_t steps);
  // Stops the threads and waits for them; the channel is closed.
  void Stop();

 private:
  const Scenario& scenario_;
  const TrainConfig& config_;
  const int count_;
  MakeEnv make_env_;
  int obs_size_ = 0, act_size_ = kActionSize;
  // One fragment in flight per actor: a deeper queue only adds policy lag.
  InProcessChannel channel_;
  std::vector<std::unique_ptr<Actor>> actors_;
  std::vector<std::thread> threads_;
  std::atomic<bool> stop_{false};
};

}  // namespace swarm
