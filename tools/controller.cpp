#include "tools/controller.h"

#include <stdexcept>

#include "common/log.h"
#include "learner/checkpoint.h"
#include "learner/trainer.h"
#include "world/scripted.h"
#include "world/world_model.h"

namespace swarm {

CheckpointPolicy ReadCheckpointPolicy(const std::string& path) {
  const CheckpointState st = ReadCheckpoint(path);
  CheckpointPolicy p{path, st.config(), st.scenario(), PolicyFromCheckpoint(st)};
  if (!p.snapshot)
    throw CheckpointError(path + ": the checkpoint's weights do not match its config");
  if (st.act_size() != kActionSize)
    throw CheckpointError(path + ": the checkpoint's policy acts in " +
                          std::to_string(st.act_size()) + " dimensions, the world in " +
                          std::to_string(kActionSize));
  return p;
}

std::string ObservationMismatch(const CheckpointPolicy& policy, const Scenario& scenario) {
  const ObservationLayout want(policy.scenario), have(scenario);
  std::string out;
  for (const ObservationBlockInfo& b : kObservationBlocks) {
    const int w = (want.*b.block).width, h = (have.*b.block).width;
    if (w == h) continue;
    out += (out.empty() ? "checkpoint " + policy.path + " expects " : "; expects ") +
           fmt::format("{} {} ({} block width {}), scenario {} gives {} ({} block width {})",
                       b.count(policy.scenario), b.unit, b.name, w, scenario.name(),
                       b.count(scenario), b.name, h);
  }
  if (out.empty() && want.size != have.size)  // a block this list does not know yet
    out = fmt::format("checkpoint {} expects observations of {} floats, scenario {} gives {}",
                      policy.path, want.size, scenario.name(), have.size);
  return out;
}

Controller::Controller(const CheckpointPolicy* policy, const World& world) : checkpoint_(policy) {
  if (policy == nullptr) return;
  const std::string mismatch = ObservationMismatch(*policy, world.scenario());
  if (!mismatch.empty()) throw std::runtime_error(mismatch);
  policy_ =
      std::make_unique<GaussianPolicy>(world.obs_size(), kActionSize, policy->config.network(),
                                       &rng_, policy->config.algorithm() == SAC);
  if (!policy_->Load(*policy->snapshot))
    throw std::runtime_error(policy->path + ": the policy expects other observations than " +
                             world.scenario().name() + " gives");
}

std::string Controller::name() const { return checkpoint_ ? checkpoint_->path : "scripted"; }

void Controller::Begin(int agents) {
  if (policy_ && policy_->recurrent()) policy_->ResetState(agents);
}

void Controller::Act(const World& world, std::span<const float> obs, std::span<float> actions) {
  if (!policy_) {
    ScriptedActions(world, actions);
    return;
  }
  const int n = world.num_agents();
  logp_.resize(n);
  policy_->Act(obs, n, &rng_, /*deterministic=*/true, actions, logp_);
}

EpisodeResult PlayEpisode(World* world, Controller* controller, int episode,
                          const std::function<void(const World&)>& each_step) {
  const int n = world->num_agents();
  std::vector<float> actions(static_cast<size_t>(kActionSize) * n), rewards(n);
  std::vector<float> obs(static_cast<size_t>(n) * world->obs_size());
  world->Observe(obs);
  controller->Begin(n);
  EpisodeMetrics metrics;
  metrics.Begin(*world, episode);
  for (bool done = false; !done;) {
    controller->Act(*world, obs, actions);
    done = world->Step(actions, obs, rewards);  // the next observations, as Observe writes them
    metrics.Record(*world);
    if (each_step) each_step(*world);
  }
  return metrics.Finish(*world);
}

}  // namespace swarm
