// swarm_learner: trains a policy with PPO, TPPO or SAC. By default it serves swarm_actor
// processes over Cyclone DDS (partition "swarm.<run id>"); with --local-actors N the actors
// run as threads of this process through the in-process transport.
#include <google/protobuf/text_format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "common/allocator.h"
#include "common/cli.h"
#include "common/dds/transport.h"
#include "learner/config.h"
#include "tools/local_run.h"
#include "world/scenario.h"

namespace {

constexpr const char* kUsage =
    R"(usage: swarm_learner --config FILE --scenario FILE --run-dir DIR [options]

Trains a shared policy for all agents with PPO, TPPO or SAC (configs/*.pbtxt). By default
it publishes the run over DDS and trains on what swarm_actor processes (started with the
same --run) send; with --local-actors the actors are threads of this process.

  --config FILE       training config (protobuf text format, configs/*.pbtxt)
  --scenario FILE     scenario (scenarios/*.pbtxt)
  --run-dir DIR       where metrics.csv, status.json, curves.png and checkpoints go
  --run ID            the run's id and DDS partition (default: the run directory's name)
  --domain D          DDS domain id (default 0)
  --actors N          DDS, synchronous configs: the actors that make up one version
  --local-actors N    no DDS: N actor threads, each with the config's envs_per_actor worlds
  --steps T           stop after T agent-steps (default: the config's total_steps)
  --resume            continue from the newest checkpoint in the run directory
  --seed S            seed (default: the config's)
  --quiet             no progress lines
  --help              this text

DDS: without CYCLONEDDS_URI every process binds the loopback interface, multicast off;
set CYCLONEDDS_URI to a Cyclone XML configuration to reach actors on other hosts.
)";

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct Options {
  std::string config, scenario, run_dir, run;
  int local_actors = 0;  // 0: DDS
  int actors = 0;        // DDS synchronous mode
  int domain = 0;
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
      o.local_actors = static_cast<int>(args.Number());
      if (o.local_actors < 1 || o.local_actors > 256)
        args.Usage("--local-actors must be in [1, 256]");
    } else if (arg == "--actors") {
      o.actors = static_cast<int>(args.Number());
      if (o.actors < 1 || o.actors > 4096) args.Usage("--actors must be in [1, 4096]");
    } else if (arg == "--run") {
      o.run = args.Value();
    } else if (arg == "--domain") {
      o.domain = static_cast<int>(args.Number());
      if (o.domain > 230) args.Usage("--domain must be in [0, 230]");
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
  if (o.run.empty()) o.run = std::filesystem::path(o.run_dir).filename().string();
  if (o.run.empty()) o.run = std::filesystem::path(o.run_dir).parent_path().filename().string();
  if (o.run.empty()) args.Usage("--run is required when --run-dir has no name");
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = Parse(argc, argv);
  swarm::KeepLargeBlocks();  // fragments cross threads in both modes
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
  run.actors = opt.local_actors;
  run.steps = opt.steps >= 0 ? opt.steps : config.total_steps();
  run.run_dir = opt.run_dir;
  run.resume = opt.resume;
  run.quiet = opt.quiet;
  run.stop = &g_stop;
  swarm::LocalRunResult r;
  if (opt.local_actors > 0) {
    r = swarm::TrainLocal(config, scenario, run);
  } else {
    if (config.synchronous() && opt.actors == 0) {
      std::fprintf(stderr,
                   "swarm_learner: %s: synchronous over DDS needs --actors N, the actors that "
                   "make up one version\n",
                   opt.config.c_str());
      return 1;
    }
    try {
      swarm::RunSpec spec;
      spec.run_id = opt.run;
      spec.learner = std::random_device{}() * 0x100000000ULL + std::random_device{}();
      spec.obs_size = swarm::ObservationSize(scenario);
      spec.act_size = 3;
      spec.scenario = scenario;
      spec.config = config;
      auto owned = std::make_unique<swarm::DdsLearnerTransport>(spec, opt.domain);
      swarm::DdsLearnerTransport& transport = *owned;
      if (!opt.quiet)
        std::fprintf(
            stderr, "swarm_learner: run %s on DDS domain %d, partition %s (%s)\n", opt.run.c_str(),
            opt.domain, swarm::PartitionOf(opt.run).c_str(),
            transport.loopback_default() ? "built-in loopback configuration" : "CYCLONEDDS_URI");
      swarm::LearnerLink link;
      link.transport = &transport;
      link.obs_size = spec.obs_size;
      link.act_size = spec.act_size;
      link.sync_actors = opt.actors;
      link.heartbeats = true;
      link.heartbeat_timeout_s = swarm::DdsLearnerTransport::kActorTimeout.count();
      r = swarm::RunLearner(config, scenario, run, link);
      // Everything is written. Cyclone can block deleting a reader that a receive thread is
      // still filling (DdsLearnerTransport's destructor works round the usual case), so the
      // DDS shutdown gets 5 s and is then abandoned: the actors see the learner's lease end.
      std::atomic<bool> closed{false};
      std::thread closer([&] {
        owned.reset();
        closed = true;
      });
      for (int i = 0; i < 100 && !closed; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (!closed) {
        std::fprintf(stderr, "swarm_learner: the DDS shutdown did not finish in 5 s; exiting\n");
        std::fflush(nullptr);
        std::_Exit(r.ok ? 0 : 1);
      }
      closer.join();
    } catch (const swarm::dds::DdsError& e) {
      std::fprintf(stderr, "swarm_learner: DDS: %s\n", e.what());
      return 1;
    }
  }
  if (!r.ok) {
    std::fprintf(stderr, "swarm_learner: %s\n", r.error.c_str());
    return 1;
  }
  return 0;
}
