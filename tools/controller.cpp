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
  CheckpointPolicy p{.path = path,
                     .config = st.config(),
                     .scenario = st.scenario(),
                     .snapshot = PolicyFromCheckpoint(st),
                     .steps = st.steps(),
                     .updates = st.updates()};
  if (!p.snapshot)
    throw CheckpointError(path + ": the checkpoint's weights do not match its config");
  if (st.act_size() != kActionSize)
    throw CheckpointError(path + ": the checkpoint's policy acts in " +
                          std::to_string(st.act_size()) + " dimensions, the world in " +
                          std::to_string(kActionSize));
  return p;
}

std::unique_ptr<GaussianPolicy> MakePolicy(const CheckpointPolicy& policy, int obs_size, Rng* rng) {
  auto net = std::make_unique<GaussianPolicy>(obs_size, kActionSize, policy.config.network(), rng,
                                              policy.config.algorithm() == SAC);
  if (!policy.snapshot || !net->Load(*policy.snapshot))
    throw CheckpointError(policy.path + ": the policy's weights do not fit observations of " +
                          std::to_string(obs_size) + " floats");
  return net;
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
  policy_ = MakePolicy(*policy, world.obs_size(), &rng_);
}

std::string Controller::name() const { return checkpoint_ ? checkpoint_->path : "scripted"; }

void Controller::Begin(int agents) {
  if (policy_ && policy_->recurrent()) policy_->ResetState(agents);
}

void Controller::Act(const World& world, std::span<const float> obs, std::span<float> actions) {
  if (!policy_) {
    ScriptedActions(world, actions);
  } else {
    const int n = world.num_agents();
    logp_.resize(n);
    policy_->Act(obs, n, &rng_, /*deterministic=*/true, actions, logp_);
  }
  if (observer_) observer_(world, obs, actions);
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
