// A task that needs memory (the classic cue-recall task): at an episode's first step each
// agent sees a cue, +1 or -1; afterwards the cue reads 0. Every step pays
// 1 - min(|a - cue|, 2) for the agent's one action. A feed-forward policy sees nothing of the
// cue after the first step, so its best is a = 0 there: an episode return of at most about
// 1 (the first step) + 0 (the rest). A policy with memory can earn `length` per episode.
// Observations: the cue, 1 at the first step (else 0), and the step / length.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "common/env.h"
#include "common/rng.h"

namespace swarm::testing {

class CueEnv : public VectorEnv {
 public:
  CueEnv(int worlds, int length, uint64_t seed)
      : worlds_(worlds), length_(length), rng_(seed), cue_(worlds), step_(worlds, 0) {
    obs_.resize(static_cast<size_t>(worlds) * kObs);
    final_obs_.resize(obs_.size());
    rewards_.resize(worlds);
    dones_.resize(worlds);
    for (int w = 0; w < worlds; ++w) Start(w);
  }
  static constexpr int kObs = 3;
  int num_worlds() const override { return worlds_; }
  int agents_per_world() const override { return 1; }
  int obs_size() const override { return kObs; }
  int act_size() const override { return 1; }

  void Step(std::span<const float> actions) override {
    for (int w = 0; w < worlds_; ++w) {
      rewards_[w] = 1.0f - std::min(std::abs(actions[w] - cue_[w]), 2.0f);
      ++step_[w];
      Observe(w);
      dones_[w] = step_[w] == length_;
      if (dones_[w]) {
        std::copy_n(&obs_[w * kObs], kObs, &final_obs_[w * kObs]);
        Start(w);
      }
    }
  }
  std::span<const float> observations() const override { return obs_; }
  std::span<const float> rewards() const override { return rewards_; }
  std::span<const uint8_t> dones() const override { return dones_; }
  std::span<const float> final_observations() const override { return final_obs_; }

 private:
  void Start(int w) {
    cue_[w] = rng_.Below(2) ? 1.0f : -1.0f;
    step_[w] = 0;
    Observe(w);
  }
  void Observe(int w) {
    float* o = &obs_[w * kObs];
    o[0] = step_[w] == 0 ? cue_[w] : 0.0f;
    o[1] = step_[w] == 0 ? 1.0f : 0.0f;
    o[2] = static_cast<float>(step_[w]) / length_;
  }

  int worlds_, length_;
  Rng rng_;
  std::vector<float> cue_;
  std::vector<int> step_;
  std::vector<float> obs_, final_obs_, rewards_;
  std::vector<uint8_t> dones_;
};

}  // namespace swarm::testing
