#include "learner/trainer.h"

#include "common/nn/schedule.h"
#include "learner/ppo_trainer.h"
#include "learner/sac_trainer.h"

namespace swarm {

float Scheduled(const TrainConfig& config, float base, double progress, float floor) {
  return nn::ScheduledRate(
      config.schedule() == LINEAR ? nn::Schedule::kLinear : nn::Schedule::kConstant, base,
      static_cast<int64_t>(progress * 1e9), 1000000000, floor);
}

void SaveRng(const Rng& rng, CheckpointState* state) {
  state->clear_rng_state();
  for (int i = 0; i < Rng::kStateWords; ++i) state->add_rng_state(rng.state()[i]);
}

bool LoadRng(const CheckpointState& state, Rng* rng) {
  if (state.rng_state_size() != Rng::kStateWords) return false;
  uint64_t words[Rng::kStateWords];
  for (int i = 0; i < Rng::kStateWords; ++i) words[i] = state.rng_state(i);
  rng->set_state(words);
  return true;
}

std::unique_ptr<Trainer> MakeTrainer(const TrainConfig& config, int obs_size, int act_size,
                                     uint64_t seed) {
  if (config.algorithm() == SAC)
    return std::make_unique<SacTrainer>(config, obs_size, act_size, seed);
  return std::make_unique<PpoTrainer>(config, obs_size, act_size, seed);
}

std::shared_ptr<PolicySnapshot> PolicyFromCheckpoint(const CheckpointState& st) {
  auto t = MakeTrainer(st.config(), st.obs_size(), st.act_size(), 0);
  if (!t->LoadState(st)) return nullptr;
  return t->Snapshot();
}

}  // namespace swarm
