#include "world/batch.h"

#include <algorithm>

#include "world/scenario.h"

namespace swarm {

WorldBatch::WorldBatch(const Scenario& scenario, int num_worlds, uint64_t seed)
    : seed_(seed),
      members_(MixtureMembers(scenario)),
      stage_(MixtureStage(members_, 0)),
      slots_(num_worlds),
      rng_(seed ^ 0x6d6978ULL) {
  const int m = static_cast<int>(members_.size());
  if (stage_.empty())  // not validated (ValidateScenario refuses a mixture with a gap): all
    for (int i = 0; i < m; ++i) stage_.push_back(i);
  for (int w = 0; w < num_worlds; ++w) {
    Slot& slot = slots_[w];
    slot.copies.resize(m);
    slot.member = stage_[w % stage_.size()];
    slot.copies[slot.member] = Build(w, slot.member);
  }
  agents_ = slots_.empty() ? 0 : world(0).num_agents();
  obs_size_ = slots_.empty() ? 0 : world(0).obs_size();
  obs_.assign(static_cast<size_t>(total_agents()) * obs_size_, 0.0f);
  final_obs_.assign(obs_.size(), 0.0f);
  rewards_.assign(total_agents(), 0.0f);
  dones_.assign(num_worlds, 0);
  for (int w = 0; w < num_worlds; ++w) world(w).Observe(ObsOf(w));
}

std::unique_ptr<World> WorldBatch::Build(int w, int m) const {
  return std::make_unique<World>(members_[m], seed_ + static_cast<uint64_t>(w + num_worlds() * m));
}

std::span<float> WorldBatch::ObsOf(int w) {
  const size_t rows = static_cast<size_t>(agents_) * obs_size_;
  return std::span<float>(obs_).subspan(static_cast<size_t>(w) * rows, rows);
}

void WorldBatch::SetProgress(float progress) {
  if (progress == progress_) return;
  progress_ = progress;
  std::vector<int> stage = MixtureStage(members_, progress);
  if (stage.empty()) return;  // a validated mixture always has one
  stage_ = std::move(stage);
  // A world that has not stepped in its episode yet (all of them when an actor joins a run
  // midway) starts it in this stage.
  for (int w = 0; w < num_worlds(); ++w)
    if (world(w).step() == 0 &&
        std::find(stage_.begin(), stage_.end(), member(w)) == stage_.end()) {
      NextEpisode(w);
      world(w).Observe(ObsOf(w));
    }
}

void WorldBatch::NextEpisode(int w) {
  Slot& slot = slots_[w];
  const int n = static_cast<int>(stage_.size());
  slot.member = n > 1 ? stage_[rng_.Below(n)] : stage_[0];
  std::unique_ptr<World>& copy = slot.copies[slot.member];
  if (copy == nullptr) {  // built already reset
    copy = Build(w, slot.member);
  } else {
    copy->Reset();
  }
}

void WorldBatch::Step(std::span<const float> actions) {
  const size_t rows = static_cast<size_t>(agents_);
  for (int w = 0; w < num_worlds(); ++w) {
    const std::span<float> obs = ObsOf(w);
    const bool done = world(w).Step(actions.subspan(w * rows * 3, rows * 3), obs,
                                    std::span<float>(rewards_).subspan(w * rows, rows));
    dones_[w] = done;
    if (observer_) observer_(w, world(w), done);
    if (done) {
      std::copy(obs.begin(), obs.end(), final_obs_.begin() + w * rows * obs_size_);
      NextEpisode(w);
      world(w).Observe(obs);
    }
  }
}

}  // namespace swarm
