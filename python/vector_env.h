// swarm.VectorEnv: a WorldBatch (world/batch.h) stepped from Python, Gymnasium-style
// (reset() -> obs, info; step(actions) -> obs, rewards, terminated, truncated, info) without
// depending on Gymnasium. Observations, rewards, dones and final observations are NumPy views
// of the batch's own buffers (no copy, as EnvPool and Sample Factory hand them out): the next
// step() overwrites them in place. Worlds whose episode ends are reset in place inside that
// step, as WorldBatch does; the info of that step carries their EpisodeResult.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "idl/scenario.pb.h"
#include "world/batch.h"
#include "world/metrics.h"

namespace swarm::python {

namespace py = pybind11;

// Rethrows the current exception, a reader's error about `path`, as FileNotFoundError (with
// its message) when there is no such file; as it is otherwise.
[[noreturn]] void RethrowAsFileNotFound(const std::string& path);

class PyVectorEnv {
 public:
  // Reads the scenario at `path` (a ConfigError with the reader's message when it cannot).
  // `training`: fly TrainingScenario (its `training` overlay and mixture, as the actors do);
  // otherwise the scenario as written, as swarm_eval and swarm_sim fly it.
  PyVectorEnv(const std::string& path, int num_envs, uint64_t seed, bool training);
  // Views handed out may keep the batch alive after this: it stops calling back into this.
  ~PyVectorEnv();
  PyVectorEnv(const PyVectorEnv&) = delete;
  PyVectorEnv& operator=(const PyVectorEnv&) = delete;

  // Builds the batch anew from `seed` (default: the constructor's), world w seeded seed + w,
  // at the progress of the last set_progress (so that a reset gives what a new VectorEnv
  // given that progress would); nothing is rebuilt when the batch has not stepped since it
  // was built from that seed at that progress. Returns (obs, info).
  py::tuple Reset(std::optional<uint64_t> seed);
  // Returns (obs, rewards, terminated, truncated, info). The GIL is released while the
  // worlds step.
  py::tuple Step(const py::handle& actions);
  void SetProgress(float progress);

  int num_envs() const { return num_envs_; }
  int agents_per_world() const { return batch_->agents_per_world(); }
  int num_agents() const { return batch_->total_agents(); }
  int obs_size() const { return batch_->obs_size(); }
  int act_size() const { return batch_->act_size(); }
  uint64_t seed() const { return seed_; }
  bool training() const { return training_; }
  const std::string& path() const { return path_; }
  const Scenario& scenario() const { return scenario_; }

  const py::array& observations() const { return obs_; }
  const py::array& rewards() const { return rewards_; }
  const py::array& dones() const { return dones_; }
  const py::array& final_observations() const { return final_obs_; }
  // The metrics of the state now: each world's surround fraction and communication-graph
  // components (after its last step, before a reset that step made).
  py::dict Info() const;

  // For the controllers: the batch, a number that changes whenever it is rebuilt, and the
  // steps it has taken since.
  WorldBatch& batch() { return *batch_; }
  uint64_t generation() const { return generation_; }
  int64_t steps() const { return steps_; }
  // Throws RuntimeError when another thread is inside step() or reset() (`what` names the
  // caller).
  void CheckIdle(const char* what) const;

 private:
  void Build(uint64_t seed);
  // Zero-copy views of the new batch's buffers, read-only (what the controllers read is what
  // the world wrote); each keeps the batch alive.
  void MakeViews();
  // Called by WorldBatch after each world's step (GIL released: C++ only).
  void Observe(int w, const World& world, bool done);
  // `actions` as Step takes them, or a Python exception naming what is wrong.
  std::span<const float> CheckedActions(const py::handle& actions) const;

  std::string path_;
  Scenario scenario_;
  int num_envs_ = 0;
  uint64_t seed_ = 0;
  bool training_ = false;
  std::shared_ptr<WorldBatch> batch_;
  uint64_t generation_ = 0;
  int64_t steps_ = 0;                        // since the batch was built
  float progress_ = 0, built_progress_ = 0;  // set_progress's, and the batch's at its build
  bool busy_ = false;                        // inside Step or Reset (with the GIL released)

  std::vector<EpisodeMetrics> metrics_;
  std::vector<int> episodes_;  // episodes each world has finished since the build
  std::vector<double> surround_;
  std::vector<int32_t> components_;
  std::vector<std::pair<int, EpisodeResult>> ended_;  // in the last step

  py::array obs_, rewards_, dones_, final_obs_, terminated_;
};

}  // namespace swarm::python
