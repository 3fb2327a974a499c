#include "actor/actor.h"

#include <algorithm>

#include "world/batch.h"

namespace swarm {

Actor::Actor(const Scenario& scenario, const TrainConfig& config, uint64_t incarnation,
             uint64_t seed, ActorChannel* channel)
    : Actor(std::make_unique<WorldBatch>(scenario, config.envs_per_actor(), seed), config,
            incarnation, seed, channel) {}

Actor::Actor(std::unique_ptr<VectorEnv> env, const TrainConfig& config, uint64_t incarnation,
             uint64_t seed, ActorChannel* channel)
    : config_(config),
      incarnation_(incarnation),
      rng_(seed ^ 0x5eed5eedULL),
      channel_(channel),
      env_(std::move(env)),
      policy_(env_->obs_size(), env_->act_size(), config.network(), &rng_,
              config.algorithm() == SAC) {}

int FragmentSteps(const TrainConfig& config, int agents, int64_t samples) {
  if (samples <= 0) samples = config.buffer_size();
  const int64_t n = std::max(1, agents), horizon = std::max(1, config.time_horizon());
  int64_t steps = std::clamp<int64_t>((samples + n - 1) / n, 1, horizon);
  if (config.network().lstm_size() == 0) return static_cast<int>(steps);
  const int64_t l = config.network().sequence_length();
  steps = (steps + l - 1) / l * l;
  if (steps > horizon) steps -= l;
  return static_cast<int>(std::max(l, steps));
}

ActorStatus Actor::Status() const {
  ActorStatus a;
  a.actor = incarnation_;
  a.steps = static_cast<uint64_t>(steps_.load());
  a.policy_version = policy_version_;
  a.fragments = static_cast<uint64_t>(fragments_.load());
  a.envs = static_cast<uint32_t>(envs());
  a.agents = static_cast<uint32_t>(agents());
  return a;
}

// Asynchronous: once max_policy_lag + 1 fragments are out on one version, wait for the next,
// for kStallWait at most. The learner takes about one fragment per actor per update, so any
// later one would reach it more than max_policy_lag versions late and be dropped; and an
// actor that goes on writing to a learner that has stopped taking holds up the learner's DDS
// shutdown. The time limit keeps a learner that is short of data (actors gone, parts dropped)
// supplied.
std::shared_ptr<const PolicySnapshot> Actor::NextPolicy(
    std::shared_ptr<const PolicySnapshot> policy, bool first_fragment, int64_t* on_version) {
  const int64_t per_version = static_cast<int64_t>(config_.max_policy_lag()) + 1;
  std::shared_ptr<const PolicySnapshot> next = policy;
  if (config_.synchronous() && !first_fragment) {
    next = channel_->WaitPolicy(policy->version + 1);
    if (!next) return nullptr;
    policy_.Load(*next);
  } else if (*on_version >= per_version) {
    ++waits_;
    next = channel_->WaitPolicy(policy->version + 1, kStallWait);
    if (!next) return nullptr;
    if (next != policy) policy_.Load(*next);
    *on_version = 0;  // a new version, a restarted learner's, or the time limit
  } else if (auto latest = channel_->LatestPolicy(); latest && latest != policy) {
    next = latest;  // a new version, or a restarted learner's weights
    policy_.Load(*next);
  }
  if (next != policy) *on_version = 0;
  return next;
}

void Actor::Collect(const PolicySnapshot& policy, int horizon, uint64_t sequence,
                    const std::atomic<bool>& stop, Fragment* out) {
  VectorEnv& env = *env_;
  const int agents = env.total_agents(), per_world = env.agents_per_world();
  const int obs_size = env.obs_size(), act = env.act_size();
  const int seq = policy_.recurrent() ? config_.network().sequence_length() : 0;
  const size_t state = policy_.state_size();
  Fragment& f = *out;
  f.actor = incarnation_;
  f.sequence = sequence;
  f.policy_version = policy.version;
  f.steps = horizon;
  f.agents = agents;
  f.obs_size = obs_size;
  f.act_size = act;
  f.obs.resize(static_cast<size_t>(horizon + 1) * agents * obs_size);
  f.actions.resize(static_cast<size_t>(horizon) * agents * act);
  f.logp.resize(static_cast<size_t>(horizon) * agents);
  f.rewards.resize(static_cast<size_t>(horizon) * agents);
  f.dones.resize(static_cast<size_t>(horizon) * agents);
  if (seq > 0) f.initial_state.resize(horizon / seq * agents * state);
  const auto obs0 = env.observations();
  std::copy(obs0.begin(), obs0.end(), f.obs.begin());
  for (int t = 0; t < horizon && !stop.load(); ++t) {
    const size_t row = static_cast<size_t>(t) * agents;
    if (seq > 0 && t % seq == 0)
      policy_.CopyState(
          std::span<float>(&f.initial_state[t / seq * agents * state], agents * state));
    std::span<float> a(&f.actions[row * act], static_cast<size_t>(agents) * act);
    policy_.Act(env.observations(), agents, &rng_, false, a,
                std::span<float>(&f.logp[row], agents));
    env.Step(a);
    const auto r = env.rewards();
    std::copy(r.begin(), r.end(), f.rewards.begin() + row);
    for (int w = 0; w < env.num_worlds(); ++w) {
      float sum = 0;
      for (int k = 0; k < per_world; ++k) sum += r[w * per_world + k];
      episode_return_[w] += sum / per_world;
      const uint8_t done = env.dones()[w];
      std::fill_n(f.dones.begin() + row + w * per_world, per_world, done);
      if (done) {
        if (seq > 0) policy_.ResetRows(w * per_world, per_world);
        const auto fin =
            env.final_observations().subspan(static_cast<size_t>(w) * per_world * obs_size,
                                             static_cast<size_t>(per_world) * obs_size);
        f.final_obs.insert(f.final_obs.end(), fin.begin(), fin.end());
        f.episode_returns.push_back(episode_return_[w]);
        episode_return_[w] = 0;
      }
    }
    const auto o = env.observations();
    std::copy(o.begin(), o.end(), f.obs.begin() + (row + agents) * obs_size);
    steps_ += agents;
  }
}

void Actor::Run(const std::atomic<bool>& stop) {
  policy_.ResetState(env_->total_agents());
  std::shared_ptr<const PolicySnapshot> policy = channel_->WaitPolicy(0);
  if (!policy || !policy_.Load(*policy)) return;
  episode_return_.assign(env_->num_worlds(), 0.0f);
  uint64_t sequence = 0;
  int64_t on_version = 0;
  while (!stop.load()) {
    policy = NextPolicy(std::move(policy), sequence == 0, &on_version);
    if (!policy) return;
    Fragment f;
    env_->SetProgress(policy->progress);
    Collect(*policy, FragmentSteps(config_, env_->total_agents(), policy->fragment_samples),
            sequence++, stop, &f);
    policy_version_ = policy->version;
    if (stop.load() || !channel_->Publish(std::move(f))) return;
    ++fragments_;
    ++on_version;
  }
}

}  // namespace swarm
