// Training in one process for the tests: the learner's loop and actor threads joined by the
// in-process channel, as swarm_learner --local-actors wires them.
#pragma once

#include <spdlog/spdlog.h>

#include <string>

#include "actor/local_actors.h"
#include "learner/loop.h"
#include "world/scenario.h"

namespace swarm::testing {

struct LocalRun {
  int actors = 2;
  int64_t steps = 0;
  std::string run_dir;            // empty: no files
  LocalActors::MakeEnv make_env;  // null: the scenario's worlds
};

inline LearnerResult TrainLocal(const TrainConfig& config, const Scenario& scenario,
                                const LocalRun& o) {
  spdlog::set_level(spdlog::level::warn);  // no progress lines in test logs
  const Scenario trained = TrainingScenario(scenario);
  LocalActors actors(trained, config, o.actors, o.make_env);
  LearnerOptions run;
  run.obs_size = actors.obs_size(), run.act_size = actors.act_size();
  run.steps = o.steps;
  run.run_dir = o.run_dir;
  run.sync_actors = actors.count();
  run.on_start = [&](int64_t steps) { actors.Start(steps); };
  run.on_stop = [&] { actors.Stop(); };
  const auto trainer = MakeTrainer(config, run.obs_size, run.act_size, config.seed());
  return RunLearner(config, scenario, trainer.get(), actors.channel(), run);
}

}  // namespace swarm::testing
