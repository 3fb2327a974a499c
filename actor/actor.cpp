#include "actor/actor.h"

#include <algorithm>

namespace swarm {

Actor::Actor(const Scenario& scenario, const TrainConfig& config, uint64_t incarnation,
             uint64_t seed, Transport* transport)
    : config_(config),
      incarnation_(incarnation),
      rng_(seed ^ 0x5eed5eedULL),
      transport_(transport),
      batch_(scenario, config.envs_per_actor(), seed),
      policy_(batch_.obs_size(), 3, config.network(), &rng_, config.algorithm() == SAC) {}

void Actor::Run(const std::atomic<bool>& stop) {
  const int agents = batch_.total_agents(), per_world = batch_.agents_per_world();
  // A fragment holds time_horizon steps, or fewer when that would overfill the learner's
  // buffer on its own.
  const int obs_size = batch_.obs_size(), act = 3;
  const int horizon =
      std::clamp(config_.buffer_size() / std::max(1, agents), 1, config_.time_horizon());
  std::shared_ptr<const PolicySnapshot> policy = transport_->WaitPolicy(0);
  if (!policy || !policy_.Load(*policy)) return;
  std::vector<float> episode_return(batch_.num_worlds(), 0.0f);
  uint64_t sequence = 0;
  while (!stop.load()) {
    if (config_.synchronous() && sequence > 0) {
      policy = transport_->WaitPolicy(policy->version + 1);
      if (!policy) return;
      policy_.Load(*policy);
    } else if (auto latest = transport_->LatestPolicy();
               latest && latest->version != policy->version) {
      policy = latest;
      policy_.Load(*policy);
    }
    Fragment f;
    f.actor = incarnation_;
    f.sequence = sequence++;
    f.policy_version = policy->version;
    f.steps = horizon;
    f.agents = agents;
    f.obs_size = obs_size;
    f.act_size = act;
    f.obs.resize(static_cast<size_t>(horizon + 1) * agents * obs_size);
    f.actions.resize(static_cast<size_t>(horizon) * agents * act);
    f.logp.resize(static_cast<size_t>(horizon) * agents);
    f.rewards.resize(static_cast<size_t>(horizon) * agents);
    f.dones.resize(static_cast<size_t>(horizon) * agents);
    const auto obs0 = batch_.observations();
    std::copy(obs0.begin(), obs0.end(), f.obs.begin());
    for (int t = 0; t < horizon && !stop.load(); ++t) {
      const size_t row = static_cast<size_t>(t) * agents;
      std::span<float> a(&f.actions[row * act], static_cast<size_t>(agents) * act);
      policy_.Act(batch_.observations(), agents, &rng_, false, a,
                  std::span<float>(&f.logp[row], agents));
      batch_.Step(a);
      const auto r = batch_.rewards();
      std::copy(r.begin(), r.end(), f.rewards.begin() + row);
      for (int w = 0; w < batch_.num_worlds(); ++w) {
        float sum = 0;
        for (int k = 0; k < per_world; ++k) sum += r[w * per_world + k];
        episode_return[w] += sum / per_world;
        const uint8_t done = batch_.dones()[w];
        std::fill_n(f.dones.begin() + row + w * per_world, per_world, done);
        if (done) {
          const auto fin =
              batch_.final_observations().subspan(static_cast<size_t>(w) * per_world * obs_size,
                                                  static_cast<size_t>(per_world) * obs_size);
          f.final_obs.insert(f.final_obs.end(), fin.begin(), fin.end());
          f.episode_returns.push_back(episode_return[w]);
          episode_return[w] = 0;
        }
      }
      const auto o = batch_.observations();
      std::copy(o.begin(), o.end(), f.obs.begin() + (row + agents) * obs_size);
      steps_ += agents;
    }
    if (stop.load() || !transport_->Publish(std::move(f))) return;
  }
}

}  // namespace swarm
