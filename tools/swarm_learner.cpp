// swarm_learner: trains a policy with PPO, TPPO or SAC. Actors run as threads in this process
// (--local-actors N) and reach the learner through the in-process transport; the DDS
// transport and separate actor processes come with issue 4.
#include <google/protobuf/text_format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "common/cli.h"
#include "learner/config.h"
#include "tools/local_run.h"
#include "world/scenario.h"

namespace {

constexpr const char* kUsage =
    R"(usage: swarm_learner --config FILE --scenario FILE --run-dir DIR [options]

Trains a shared policy for all agents with PPO, TPPO or SAC (configs/*.pbtxt), the
actors running as threads of this process.

  --config FILE       training config (protobuf text format, configs/*.pbtxt)
  --scenario FILE     scenario (scenarios/*.pbtxt)
  --run-dir DIR       where metrics.csv, curves.png and checkpoints go
  --local-actors N    actor threads (default 2), each with the config's envs_per_actor worlds
  --steps T           stop after T agent-steps (default: the config's total_steps)
  --resume            continue from the newest checkpoint in the run directory
  --seed S            seed (default: the config's)
  --quiet             no progress lines
  --help              this text
)";

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct Options {
  std::string config, scenario, run_dir;
  int actors = 2;
  int64_t steps = -1;
  bool resume = false, quiet = false, has_seed = false;
  uint64_t seed = 0;
};

Options Parse(int argc, char** argv) {
  Options o;
  swarm::Args args(argc, argv, "swarm_learner", kUsage);
  while (args.Next()) {
    const std::string& arg = args.arg();
    if (arg == "--config") {
      o.config = args.Value();
    } else if (arg == "--scenario") {
      o.scenario = args.Value();
    } else if (arg == "--run-dir") {
      o.run_dir = args.Value();
    } else if (arg == "--local-actors") {
      o.actors = static_cast<int>(args.Number());
    } else if (arg == "--steps") {
      o.steps = args.Number();
    } else if (arg == "--seed") {
      o.seed = args.Number();
      o.has_seed = true;
    } else if (arg == "--resume") {
      o.resume = true;
    } else if (arg == "--quiet") {
      o.quiet = true;
    } else {
      args.Usage("unknown option " + arg);
    }
  }
  if (o.config.empty()) args.Usage("--config is required");
  if (o.scenario.empty()) args.Usage("--scenario is required");
  if (o.run_dir.empty()) args.Usage("--run-dir is required");
  if (o.actors < 1 || o.actors > 256) args.Usage("--local-actors must be in [1, 256]");
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = Parse(argc, argv);
  swarm::TrainConfig config;
  swarm::Scenario scenario;
  try {
    config = swarm::LoadTrainConfig(opt.config);
    scenario = swarm::LoadScenario(opt.scenario);
  } catch (const swarm::ConfigError& e) {
    std::fprintf(stderr, "swarm_learner: %s\n", e.what());
    return 1;
  }
  if (opt.has_seed) config.set_seed(opt.seed);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  swarm::LocalRunOptions run;
  run.actors = opt.actors;
  run.steps = opt.steps >= 0 ? opt.steps : config.total_steps();
  run.run_dir = opt.run_dir;
  run.resume = opt.resume;
  run.quiet = opt.quiet;
  run.stop = &g_stop;
  const swarm::LocalRunResult r = swarm::TrainLocal(config, scenario, run);
  if (!r.ok) {
    std::fprintf(stderr, "swarm_learner: %s\n", r.error.c_str());
    return 1;
  }
  return 0;
}
