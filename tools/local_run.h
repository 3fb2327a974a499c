// Training in one process: the learner and N actor threads joined by the in-process
// transport (swarm_learner --local-actors). Used by swarm_learner and by the learning tests.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/env.h"
#include "idl/scenario.pb.h"
#include "idl/train_config.pb.h"

namespace swarm {

struct LocalRunOptions {
  int actors = 2;
  int64_t steps = 0;                        // agent-steps to train for
  std::string run_dir;                      // metrics.csv, curves.png, checkpoints; empty: no files
  bool resume = false;                      // continue from run_dir's newest checkpoint
  bool quiet = false;                       // no progress lines
  const std::atomic<bool>* stop = nullptr;  // set to end the run early (Ctrl-C)
  // Tests: each actor steps make_env(seed) instead of the scenario's worlds.
  std::function<std::unique_ptr<VectorEnv>(uint64_t seed)> make_env;
};

struct LocalRunResult {
  bool ok = true;
  std::string error;  // why the run could not start or finish
  int64_t steps = 0, updates = 0, episodes = 0;
  std::vector<double> mcr;  // MCR after each update (NaN before any episode ended)
  std::map<std::string, int64_t> rejected;
  std::string checkpoint;      // the last one written
  std::vector<float> weights;  // every parameter at the end, flattened (tests)
};

LocalRunResult TrainLocal(const TrainConfig& config, const Scenario& scenario,
                          const LocalRunOptions& options);

}  // namespace swarm
