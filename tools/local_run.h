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
#include "common/transport.h"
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
  std::vector<double> mcr;                  // MCR after each update (NaN before any episode ended)
  std::map<std::string, int64_t> rejected;  // by reason
  int incarnations = 0;                     // distinct actors whose fragments were used
  std::string checkpoint;                   // the last one written
  std::vector<float> weights;               // every parameter at the end, flattened (tests)
};

LocalRunResult TrainLocal(const TrainConfig& config, const Scenario& scenario,
                          const LocalRunOptions& options);

// How the learner's loop reaches its actors.
struct LearnerLink {
  Transport* transport = nullptr;
  int obs_size = 0, act_size = 3;
  // Synchronous mode: how many actors' fragments make one version.
  int sync_actors = 1;
  // Whether the transport reports actors by heartbeat (DDS); their joining and going is
  // then printed and counted.
  bool heartbeats = false;
  int64_t heartbeat_timeout_s = 3;
  // Called once the first policy is published, with the step count the run starts from,
  // and when the loop ends.
  std::function<void(int64_t steps)> start;
  std::function<void()> stop;
};

// The learner's loop over any transport: intake, updates, progress line, metrics.csv,
// status.json, checkpoints, curves (TrainLocal runs it with actor threads).
LocalRunResult RunLearner(const TrainConfig& config, const Scenario& scenario,
                          const LocalRunOptions& options, const LearnerLink& link);

}  // namespace swarm
