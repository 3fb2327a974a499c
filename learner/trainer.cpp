#include "learner/trainer.h"

#include "learner/ppo_trainer.h"
#include "learner/sac_trainer.h"

namespace swarm {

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
