// The learner's loop: take -> intake -> trainer -> publish, over any LearnerChannel (DDS to
// actor processes, or in-process to actor threads), with resume, checkpoints and the run log.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "common/channel.h"
#include "idl/scenario.pb.h"
#include "idl/train_config.pb.h"
#include "learner/trainer.h"

namespace swarm {

struct LearnerOptions {
  int obs_size = 0, act_size = kActionSize;  // what fragments must carry
  int64_t steps = 0;                         // agent-steps to train for
  std::string run_dir;  // metrics.csv, status.json, curves.png, checkpoints; empty: no files
  bool resume = false;  // continue from run_dir's newest checkpoint
  const std::atomic<bool>* stop = nullptr;  // set to end the run early (Ctrl-C)
  // Synchronous mode: how many actors' fragments make one version; also each actor's share
  // of a buffer when actors are not counted by heartbeat.
  int sync_actors = 1;
  // Whether the channel reports actors by heartbeat (DDS): their joining and going is then
  // logged, and the live ones share each buffer.
  bool heartbeats = false;
  // Called once the first policy is published, with the step count the run starts from (to
  // start actor threads), and when the loop ends.
  std::function<void(int64_t steps)> on_start;
  std::function<void()> on_stop;
};

inline constexpr size_t kMcrKept = 4096;

struct LearnerResult {
  bool ok = true;
  std::string error;  // why the run could not start or finish
  int64_t steps = 0, updates = 0, episodes = 0;
  // MCR after each update (NaN before any episode ended): the last kMcrKept to 2 kMcrKept.
  std::vector<double> mcr;
  std::map<std::string, int64_t> rejected;  // by reason: the intake's and the channel's
  int incarnations = 0;                     // distinct actors whose fragments were used
  std::string checkpoint;                   // the last one written
  std::vector<float> weights;               // every parameter at the end, flattened (tests)
};

LearnerResult RunLearner(const TrainConfig& config, const Scenario& scenario, Trainer* trainer,
                         LearnerChannel* channel, const LearnerOptions& options);

}  // namespace swarm
