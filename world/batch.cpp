#include "world/batch.h"

#include <algorithm>

namespace swarm {

WorldBatch::WorldBatch(const Scenario& scenario, int num_worlds, uint64_t seed) {
  for (int w = 0; w < num_worlds; ++w)
    worlds_.push_back(std::make_unique<World>(scenario, seed + static_cast<uint64_t>(w)));
  agents_ = worlds_.empty() ? 0 : worlds_[0]->num_agents();
  obs_size_ = worlds_.empty() ? 0 : worlds_[0]->obs_size();
  obs_.assign(static_cast<size_t>(total_agents()) * obs_size_, 0.0f);
  final_obs_.assign(obs_.size(), 0.0f);
  rewards_.assign(total_agents(), 0.0f);
  dones_.assign(num_worlds, 0);
  for (int w = 0; w < num_worlds; ++w)
    worlds_[w]->Observe(std::span<float>(obs_).subspan(static_cast<size_t>(w) * agents_ * obs_size_,
                                                       static_cast<size_t>(agents_) * obs_size_));
}

void WorldBatch::Step(std::span<const float> actions) {
  const size_t rows = static_cast<size_t>(agents_);
  for (int w = 0; w < num_worlds(); ++w) {
    World& world = *worlds_[w];
    const std::span<float> obs =
        std::span<float>(obs_).subspan(w * rows * obs_size_, rows * obs_size_);
    const bool done = world.Step(actions.subspan(w * rows * 3, rows * 3), obs,
                                 std::span<float>(rewards_).subspan(w * rows, rows));
    dones_[w] = done;
    if (done) {
      std::copy(obs.begin(), obs.end(), final_obs_.begin() + w * rows * obs_size_);
      world.Reset();
      world.Observe(obs);
    }
  }
}

}  // namespace swarm
