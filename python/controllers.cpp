#include "python/controllers.h"

#include <stdexcept>
#include <string>

#include "common/messages.h"
#include "learner/checkpoint.h"
#include "world/scenario.h"

namespace swarm::python {

namespace {

CheckpointPolicy ReadPolicy(const std::string& path) {
  try {
    return ReadCheckpointPolicy(path);  // CheckpointError naming the file
  } catch (const CheckpointError&) {
    RethrowAsFileNotFound(path);
  }
}

}  // namespace

PyPolicy::PyPolicy(const std::string& path) : checkpoint_(ReadPolicy(path)) {
  net_ = MakePolicy(checkpoint_, ObservationSize(checkpoint_.scenario), &rng_);
}

py::array PyPolicy::Act(const py::handle& obs) {
  if (!py::isinstance<py::array_t<float>>(obs))
    throw py::value_error("Policy.act: observations must be a float32 numpy.ndarray");
  const auto o = py::reinterpret_borrow<py::array>(obs);
  if (o.ndim() != 2 || o.shape(1) != obs_size() || !(o.flags() & py::array::c_style))
    throw py::value_error("Policy.act: observations must be a C-contiguous (rows, " +
                          std::to_string(obs_size()) + ") array, the checkpoint's layout");
  const int rows = static_cast<int>(o.shape(0));
  py::array_t<float> actions({static_cast<py::ssize_t>(rows), py::ssize_t{kActionSize}});
  logp_.resize(rows);
  net_->Act({static_cast<const float*>(o.data()), static_cast<size_t>(rows) * obs_size()}, rows,
            &rng_, /*deterministic=*/true,
            {actions.mutable_data(), static_cast<size_t>(rows) * kActionSize}, logp_);
  return actions;
}

PyController::PyController(py::object env, py::object policy)
    : env_object_(std::move(env)), policy_object_(std::move(policy)) {
  if (!py::isinstance<PyVectorEnv>(env_object_))
    throw py::type_error("Controller: env must be a swarm.VectorEnv, not " +
                         std::string(py::str(py::type::of(env_object_).attr("__name__"))));
  if (!policy_object_.is_none() && !py::isinstance<PyPolicy>(policy_object_))
    throw py::type_error("Controller: policy must be a swarm.Policy or None, not " +
                         std::string(py::str(py::type::of(policy_object_).attr("__name__"))));
  env_ = env_object_.cast<PyVectorEnv*>();
  if (!policy_object_.is_none()) policy_ = &policy_object_.cast<PyPolicy&>().checkpoint();
  Bind();
}

std::string PyController::name() const { return policy_ ? policy_->path : "scripted"; }

void PyController::Bind() {
  env_->CheckIdle("Controller");
  WorldBatch& batch = env_->batch();
  flyers_.clear();
  for (int w = 0; w < batch.num_worlds(); ++w) {
    try {
      flyers_.push_back(std::make_unique<Controller>(policy_, batch.world(w)));
    } catch (const std::runtime_error& e) {  // the policy cannot observe this scenario
      throw py::value_error(std::string("Controller: ") + e.what());
    }
    flyers_.back()->Begin(batch.agents_per_world());
  }
  generation_ = env_->generation();
  acted_at_ = env_->steps();
}

py::array PyController::Act() {
  env_->CheckIdle("Controller.act");
  if (env_->generation() != generation_) Bind();  // reset() rebuilt the batch
  WorldBatch& batch = env_->batch();
  const int n = batch.agents_per_world(), obs_size = batch.obs_size();
  // Worlds the last step reset start a new episode (a recurrent policy's memory empty); once
  // per step, however often Act is called.
  if (env_->steps() != acted_at_) {
    for (int w = 0; w < batch.num_worlds(); ++w)
      if (batch.dones()[w]) flyers_[w]->Begin(n);
    acted_at_ = env_->steps();
  }
  py::array_t<float> actions(
      {static_cast<py::ssize_t>(batch.total_agents()), py::ssize_t{kActionSize}});
  const std::span<float> out(actions.mutable_data(),
                             static_cast<size_t>(batch.total_agents()) * kActionSize);
  for (int w = 0; w < batch.num_worlds(); ++w)
    flyers_[w]->Act(batch.world(w),
                    batch.observations().subspan(static_cast<size_t>(w) * n * obs_size,
                                                 static_cast<size_t>(n) * obs_size),
                    out.subspan(static_cast<size_t>(w) * n * kActionSize,
                                static_cast<size_t>(n) * kActionSize));
  return actions;
}

}  // namespace swarm::python
