// The Python module `swarm`: its classes, their documentation, and the C++ errors as Python
// exceptions (docs/python.md).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>

#include "common/text_proto.h"
#include "learner/checkpoint.h"
#include "python/controllers.h"
#include "python/vector_env.h"
#include "world/metrics.h"

namespace py = pybind11;

namespace swarm::python {
namespace {

constexpr const char* kVectorEnvDoc = R"(VectorEnv(scenario, num_envs, seed, training=False)

num_envs worlds of the scenario file `scenario` (.pbtxt) stepped as one batch (C++
WorldBatch); world w is seeded seed + w. All agents of all worlds are rows of one matrix:
observations (num_envs * agents_per_world, observation_size) float32, rewards
(num_envs * agents_per_world,) float32, actions (num_envs * agents_per_world, 3) float32.
training=True flies the scenario as training does (its `training` overlay and mixture).

ZERO COPY: observations, rewards, dones (= truncated) and final_observations are read-only
NumPy views of the batch's own buffers; the next step() overwrites them in place (copy what
you keep, and what you change).
A reset() that rebuilds the batch returns new views; the old ones keep their last values.

A world whose episode ends (at its time limit: truncated, never terminated) is reset inside
that step: its rows of observations hold the new episode's first observation, its rows of
final_observations the last one before the reset, and info["episodes"][w] its
EpisodeResult.)";

constexpr const char* kStepDoc = R"(step(actions) -> (obs, rewards, terminated, truncated, info)

actions: C-contiguous float32 array (num_agents, 3), finite (the world clamps to [-1, 1]).
obs, rewards: views (see the class). terminated: all False (num_envs,). truncated: view of
dones (num_envs,) bool. info: {"surround": float64 (num_envs,) surround fraction after this
step, "components": int32 (num_envs,) communication-graph components, "episodes": {w:
EpisodeResult} for the worlds whose episode this step ended, and then "final_observation":
the final_observations view}. The GIL is released while the worlds step.)";

constexpr const char* kResetDoc = R"(reset(seed=None) -> (obs, info)

Builds the batch anew from `seed` (default: the constructor's) at the progress of the last
set_progress, so that the episodes that follow are those of a new VectorEnv(scenario,
num_envs, seed) given that progress: reproducible. Nothing is rebuilt while the batch has not
stepped since it was built from that seed at that progress.)";

void BindEpisodeResult(py::module_& m) {
  py::class_<EventResponse>(m, "EventResponse", "How the swarm answered one scenario event.")
      .def_readonly("step", &EventResponse::step)
      .def_readonly("lost_steps", &EventResponse::lost_steps)
      .def_readonly("resurround_steps", &EventResponse::resurround_steps)
      .def_readonly("ungrouped_steps", &EventResponse::ungrouped_steps)
      .def_readonly("regroup_steps", &EventResponse::regroup_steps)
      .def_readonly("surround", &EventResponse::surround)
      .def_readonly("target_distance", &EventResponse::target_distance);
  using R = EpisodeResult;
  py::class_<R>(m, "EpisodeResult",
                "One episode's metrics (world/metrics.h), as swarm_eval reports them.")
      .def_readonly("episode", &R::episode)
      .def_readonly("steps", &R::steps)
      .def_readonly("agents", &R::agents)
      .def_readonly("surround_fraction", &R::surround_fraction)
      .def_readonly("too_close_fraction", &R::too_close_fraction)
      .def_readonly("too_far_fraction", &R::too_far_fraction)
      .def_readonly("first_surround_step", &R::first_surround_step)
      .def_readonly("obstacle_collisions", &R::obstacle_collisions)
      .def_readonly("agent_collisions", &R::agent_collisions)
      .def_readonly("exits", &R::exits)
      .def_readonly("obstacle_collisions_per_agent", &R::obstacle_collisions_per_agent)
      .def_readonly("agent_collisions_per_agent", &R::agent_collisions_per_agent)
      .def_readonly("mean_speed", &R::mean_speed)
      .def_readonly("mean_target_distance", &R::mean_target_distance)
      .def_readonly("mean_z_offset", &R::mean_z_offset)
      .def_readonly("events", &R::events)
      .def_readonly("components_last100", &R::components_last100)
      .def_readonly("clusters_last100", &R::clusters_last100)
      .def_readonly("components_match_fraction", &R::components_match_fraction)
      .def_readonly("component_timeline", &R::component_timeline)
      .def_readonly("components_end", &R::components_end)
      .def_readonly("component_sizes_end", &R::component_sizes_end)
      .def_readonly("agents_per_target_end", &R::agents_per_target_end)
      .def_readonly("spawn_failures", &R::spawn_failures)
      .def_readonly("island_messages_per_agent_step", &R::island_messages_per_agent_step)
      .def_readonly("island_entries_per_message", &R::island_entries_per_message)
      .def_readonly("island_bytes_per_message", &R::island_bytes_per_message)
      // Means over the episode of each reward term (Eqs. 5-9) per agent-step.
      .def_readonly("navigation", &R::navigation)
      .def_readonly("organisation", &R::organisation)
      .def_readonly("safety", &R::safety)
      .def_readonly("swarm", &R::swarm)
      .def_readonly("multi_swarm", &R::multi_swarm)
      .def_readonly("penalty", &R::penalty)
      .def_readonly("closing", &R::closing)
      .def("to_json", &R::ToJson, "The episode as swarm_eval's eval.json writes it.")
      .def("__repr__", [](const R& r) {
        return "EpisodeResult(episode=" + std::to_string(r.episode) +
               ", steps=" + std::to_string(r.steps) +
               ", surround_fraction=" + std::to_string(r.surround_fraction) +
               ", agent_collisions=" + std::to_string(r.agent_collisions) +
               ", obstacle_collisions=" + std::to_string(r.obstacle_collisions) + ")";
      });
}

void BindVectorEnv(py::module_& m) {
  using E = PyVectorEnv;
  py::class_<E>(m, "VectorEnv", kVectorEnvDoc)
      .def(py::init<const std::string&, int, uint64_t, bool>(), py::arg("scenario"),
           py::arg("num_envs"), py::arg("seed"), py::arg("training") = false)
      .def("reset", &E::Reset, py::arg("seed") = py::none(), kResetDoc)
      .def("step", &E::Step, py::arg("actions"), kStepDoc)
      .def("set_progress", &E::SetProgress, py::arg("progress"),
           "Training progress in [0, 1]: a mixture's stage (world/batch.h SetProgress).")
      .def("info", &E::Info, "The info dict of the state now (no episodes).")
      .def_property_readonly("num_envs", &E::num_envs)
      .def_property_readonly("agents_per_world", &E::agents_per_world)
      .def_property_readonly("num_agents", &E::num_agents, "num_envs * agents_per_world")
      .def_property_readonly("observation_size", &E::obs_size)
      .def_property_readonly("action_size", &E::act_size)
      .def_property_readonly("seed", &E::seed, "the seed of the current batch")
      .def_property_readonly("training", &E::training)
      .def_property_readonly("scenario_path", &E::path)
      .def_property_readonly("scenario_name", [](const E& e) { return e.scenario().name(); })
      .def_property_readonly("episode_steps",
                             [](const E& e) { return e.scenario().episode_steps(); })
      .def_property_readonly("observations", &E::observations, "view; see the class")
      .def_property_readonly("rewards", &E::rewards, "view; see the class")
      .def_property_readonly("dones", &E::dones, "view (bool, one per world); see the class")
      .def_property_readonly("final_observations", &E::final_observations,
                             "view: for worlds whose episode the last step ended, their last "
                             "observations before the reset (other rows are stale)");
}

void BindControllers(py::module_& m) {
  py::class_<PyPolicy>(m, "Policy", R"(Policy(checkpoint)

A learner checkpoint's policy (swarm_learner's ckpt-*.pb), read once; deterministic actions
(the mean), as swarm_sim --policy and swarm_eval fly it.)")
      .def(py::init<const std::string&>(), py::arg("checkpoint"))
      .def("act", &PyPolicy::Act, py::arg("obs"),
           "act(obs) -> actions: obs (rows, observation_size) float32 raw observations; a new "
           "(rows, 3) float32 array. A recurrent policy keeps its memory between calls.")
      .def("reset", &PyPolicy::Reset, "Empties a recurrent policy's memory.")
      .def_property_readonly("path", [](const PyPolicy& p) { return p.checkpoint().path; })
      .def_property_readonly("observation_size", &PyPolicy::obs_size)
      .def_property_readonly("recurrent", &PyPolicy::recurrent)
      .def_property_readonly("scenario_name",
                             [](const PyPolicy& p) { return p.checkpoint().scenario.name(); });
  py::class_<PyController>(m, "Controller", R"(Controller(env, policy=None)

Flies every world of `env` as swarm_sim and swarm_eval do (tools/controller.h): the scripted
controller (it reads the worlds, not only the observations) when policy is None, else the
swarm.Policy, world by world, with the same actions to the bit.)")
      .def(py::init<py::object, py::object>(), py::arg("env"), py::arg("policy") = py::none())
      .def("act", &PyController::Act,
           "act() -> actions for the env's current observations: a new (num_agents, 3) float32 "
           "array, ready for env.step().")
      .def_property_readonly("scripted", &PyController::scripted)
      .def_property_readonly("name", &PyController::name);
  m.def(
      "ScriptedController",
      [](py::object env) { return std::make_unique<PyController>(std::move(env), py::none()); },
      py::arg("env"), "Controller(env): the scripted controller.");
}

}  // namespace
}  // namespace swarm::python

PYBIND11_MODULE(swarm, m) {
  m.doc() =
      "The drone-swarm worlds (WorldBatch), the scripted controller and checkpoint "
      "policies, from Python. See docs/python.md.";
  // Bad files raise ValueError subclasses with the readers' messages ("FILE:LINE: FIELD:
  // REASON"); a file that is not there raises FileNotFoundError with the same message.
  py::register_exception<swarm::ConfigError>(m, "ConfigError", PyExc_ValueError);
  py::register_exception<swarm::CheckpointError>(m, "CheckpointError", PyExc_ValueError);
  swarm::python::BindEpisodeResult(m);
  swarm::python::BindVectorEnv(m);
  swarm::python::BindControllers(m);
}
