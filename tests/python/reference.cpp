// python_reference: what tests/python and bench/vector_env_bench.py hold swarm.VectorEnv
// against, a WorldBatch stepped from C++ with the same scenario, worlds and seed.
//
//   python_reference SCENARIO NUM_ENVS SEED STEPS OUT [--actions FILE | --policy CKPT]
//   python_reference SCENARIO NUM_ENVS SEED STEPS --time --actions FILE
//
// Actions: the scripted controller's (by default), a checkpoint's policy through the tools'
// Controller, one per world (--policy), or read from FILE (STEPS x agents x 3 float32,
// step by step, as the Python side wrote them). OUT gets an int32 header (num_envs,
// agents, obs_size), the observations after construction, then per step the actions, the
// observations, the rewards, the dones (uint8) and the final observations, raw.
// --time writes nothing: it steps the batch with the file's actions and prints
// "agent_steps_per_s X" over the Step calls alone.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "tools/controller.h"
#include "world/batch.h"
#include "world/scenario.h"

namespace {

struct Options {
  std::string scenario, out, actions, policy;
  int envs = 0, steps = 0;
  uint64_t seed = 0;
  bool time = false;
};

[[noreturn]] void Usage(const std::string& error) {
  std::fprintf(stderr,
               "python_reference: %s\nusage: python_reference SCENARIO NUM_ENVS SEED STEPS "
               "(OUT [--actions FILE | --policy CKPT] | --time --actions FILE)\n",
               error.c_str());
  std::exit(2);
}

Options Parse(int argc, char** argv) {
  if (argc < 6) Usage("too few arguments");
  Options o;
  o.scenario = argv[1];
  o.envs = std::atoi(argv[2]);
  o.seed = std::strtoull(argv[3], nullptr, 10);
  o.steps = std::atoi(argv[4]);
  int i = 5;
  if (std::string(argv[5]) != "--time") o.out = argv[i++];
  for (; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--time") {
      o.time = true;
    } else if ((a == "--actions" || a == "--policy") && i + 1 < argc) {
      (a == "--actions" ? o.actions : o.policy) = argv[++i];
    } else {
      Usage("unknown argument " + a);
    }
  }
  if (o.envs < 1 || o.steps < 1) Usage("NUM_ENVS and STEPS must be at least 1");
  if (o.time && o.actions.empty()) Usage("--time needs --actions");
  return o;
}

std::vector<float> ReadActions(const std::string& path, size_t count) {
  std::vector<float> a(count);
  std::ifstream in(path, std::ios::binary);
  in.read(reinterpret_cast<char*>(a.data()), static_cast<std::streamsize>(count * sizeof(float)));
  if (!in) throw std::runtime_error(path + ": fewer than " + std::to_string(count) + " floats");
  return a;
}

template <class T>
void Write(std::ofstream& out, std::span<const T> v) {
  out.write(reinterpret_cast<const char*>(v.data()),
            static_cast<std::streamsize>(v.size() * sizeof(T)));
}

// The scripted controller, or the policy's Controllers, writing actions for every world.
class Flyers {
 public:
  Flyers(const std::string& policy, swarm::WorldBatch& batch) {
    if (!policy.empty()) policy_ = swarm::ReadCheckpointPolicy(policy);
    for (int w = 0; w < batch.num_worlds(); ++w)
      controllers_.push_back(
          std::make_unique<swarm::Controller>(policy_ ? &*policy_ : nullptr, batch.world(w)));
    for (auto& c : controllers_) c->Begin(batch.agents_per_world());
  }
  void Act(swarm::WorldBatch& batch, std::span<float> actions) {
    const size_t n = batch.agents_per_world(), obs = batch.obs_size();
    for (int w = 0; w < batch.num_worlds(); ++w) {
      if (batch.dones()[w]) controllers_[w]->Begin(static_cast<int>(n));
      controllers_[w]->Act(batch.world(w), batch.observations().subspan(w * n * obs, n * obs),
                           actions.subspan(w * n * 3, n * 3));
    }
  }

 private:
  std::optional<swarm::CheckpointPolicy> policy_;
  std::vector<std::unique_ptr<swarm::Controller>> controllers_;
};

// As swarm.VectorEnv flies a scenario by default: without its training overlay and mixture.
swarm::Scenario Evaluated(const std::string& path) {
  swarm::Scenario s = swarm::LoadScenario(path);
  s.clear_training();
  s.clear_mixture();
  return s;
}

int Time(const Options& o) {
  swarm::WorldBatch batch(Evaluated(o.scenario), o.envs, o.seed);
  const size_t per_step = static_cast<size_t>(batch.total_agents()) * 3;
  const std::vector<float> actions = ReadActions(o.actions, per_step * o.steps);
  const auto start = std::chrono::steady_clock::now();
  for (int t = 0; t < o.steps; ++t)
    batch.Step(std::span<const float>(actions).subspan(t * per_step, per_step));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("agent_steps_per_s %.1f\n", static_cast<double>(batch.total_agents()) * o.steps / s);
  return 0;
}

int Record(const Options& o) {
  swarm::WorldBatch batch(Evaluated(o.scenario), o.envs, o.seed);
  const size_t per_step = static_cast<size_t>(batch.total_agents()) * 3;
  std::vector<float> actions(per_step);
  std::vector<float> file;
  if (!o.actions.empty()) file = ReadActions(o.actions, per_step * o.steps);
  std::optional<Flyers> flyers;
  if (o.actions.empty()) flyers.emplace(o.policy, batch);
  std::ofstream out(o.out, std::ios::binary);
  const int header[3] = {batch.num_worlds(), batch.agents_per_world(), batch.obs_size()};
  Write<int>(out, header);
  Write(out, batch.observations());
  for (int t = 0; t < o.steps; ++t) {
    if (flyers)
      flyers->Act(batch, actions);
    else
      std::copy_n(file.begin() + t * per_step, per_step, actions.begin());
    batch.Step(actions);
    Write<float>(out, actions);
    Write(out, batch.observations());
    Write(out, batch.rewards());
    Write(out, batch.dones());
    Write(out, batch.final_observations());
  }
  out.close();
  if (!out) throw std::runtime_error(o.out + ": could not be written");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = Parse(argc, argv);
  try {
    return o.time ? Time(o) : Record(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "python_reference: %s\n", e.what());
    return 1;
  }
}
