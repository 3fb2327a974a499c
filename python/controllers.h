// What flies a swarm.VectorEnv from Python, as tools/controller.h flies a World in swarm_sim
// and swarm_eval: swarm.Policy is a checkpoint's policy, read once (deterministic actions,
// the mean); swarm.Controller flies every world of an env with the scripted controller (it
// reads the World, not only the observations) or with a Policy, world by world, so that its
// actions are the tools' to the bit.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <vector>

#include "common/policy.h"
#include "common/rng.h"
#include "python/vector_env.h"
#include "tools/controller.h"

namespace swarm::python {

class PyPolicy {
 public:
  // Reads the checkpoint (CheckpointError naming the file when it cannot).
  explicit PyPolicy(const std::string& path);

  const CheckpointPolicy& checkpoint() const { return checkpoint_; }
  int obs_size() const { return net_->obs_size(); }
  bool recurrent() const { return net_->recurrent(); }
  // The mean action of each row of `obs` (rows x obs_size float32, raw observations: the
  // checkpoint's normaliser is applied here), as a new (rows, 3) float32 array. A recurrent
  // policy carries its memory from call to call (restarted when the number of rows changes,
  // or by Reset()).
  py::array Act(const py::handle& obs);
  void Reset() { net_->ResetState(0); }

 private:
  CheckpointPolicy checkpoint_;
  Rng rng_;  // initialises the network before the checkpoint's weights replace it
  std::unique_ptr<GaussianPolicy> net_;
  std::vector<float> logp_;
};

class PyController {
 public:
  // Scripted when `policy` is None, else a PyPolicy (ValueError when it cannot observe the
  // env's scenario, in ObservationMismatch's words). Keeps both alive.
  PyController(py::object env, py::object policy);

  bool scripted() const { return policy_ == nullptr; }
  std::string name() const;
  // One action per agent for the env's current observations, as a new (num_agents, 3)
  // float32 array. A recurrent policy's memory restarts for the worlds whose episode the
  // last step ended.
  py::array Act();

 private:
  // One tools Controller per world of the env's current batch.
  void Bind();

  py::object env_object_, policy_object_;
  PyVectorEnv* env_ = nullptr;
  const CheckpointPolicy* policy_ = nullptr;
  std::vector<std::unique_ptr<Controller>> flyers_;
  uint64_t generation_ = 0;  // of the batch the flyers fly
  int64_t acted_at_ = -1;    // the env's step count at the last Act
};

}  // namespace swarm::python
