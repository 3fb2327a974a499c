// swarm_learner: trains a policy with PPO, TPPO or SAC. By default it serves swarm_actor
// processes over Cyclone DDS (partition "swarm.<run id>"); with --local-actors N the actors
// run as threads of this process through the in-process channel.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "actor/local_actors.h"
#include "common/allocator.h"
#include "common/cli.h"
#include "common/dds/channel.h"
#include "learner/config.h"
#include "learner/loop.h"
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
  --security DIR      DDS Security identity directory (./swarm certs; default:
                      $SWARM_SECURITY, none when unset)
  --actors N          DDS, synchronous configs: the actors that make up one version
  --local-actors N    no DDS: N actor threads, each with the config's envs_per_actor worlds
  --steps T           stop after T agent-steps (default: the config's total_steps)
  --resume            continue from the newest checkpoint in the run directory
  --seed S            seed (default: the config's)
  --set TEXT          config fields in protobuf text format that replace the file's, e.g.
                      --set 'buffer_size: 10240' or --set 'ppo { epochs: 2 }' (repeatable,
                      in order; a list such as network.hidden replaces the file's; the
                      result is checked as a config file is)
  --log-level LEVEL   trace, debug, info (default), warn, error or off
  --quiet             warnings and errors only (--log-level warn)
  --help              this text

DDS: without CYCLONEDDS_URI every process binds the loopback interface, multicast off;
set CYCLONEDDS_URI to a Cyclone XML configuration to reach actors on other hosts.
)";

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct Options {
  std::string config, scenario, run;
  std::vector<std::string> set;  // --set texts, in order
  int local_actors = 0;          // 0: DDS
  int domain = 0;
  int64_t steps = -1;  // -1: the config's total_steps
  bool has_seed = false;
  uint64_t seed = 0;
  swarm::LearnerOptions learner;  // run_dir, resume, sync_actors (DDS, synchronous)
};

Options Parse(int argc, char** argv) {
  Options o;
  o.learner.sync_actors = 0;
  swarm::Args args(argc, argv, "swarm_learner", kUsage);
  auto in = [&](long long n, long long lo, long long hi) {
    if (n < lo || n > hi)
      args.Usage(args.arg() + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                 "]");
    return static_cast<int>(n);
  };
  while (args.Next()) {
    const std::string& arg = args.arg();
    if (arg == "--config") {
      o.config = args.Value();
    } else if (arg == "--scenario") {
      o.scenario = args.Value();
    } else if (arg == "--run-dir") {
      o.learner.run_dir = args.Value();
    } else if (arg == "--local-actors") {
      o.local_actors = in(args.Number(), 1, 256);
    } else if (arg == "--actors") {
      o.learner.sync_actors = in(args.Number(), 1, 4096);
    } else if (arg == "--run") {
      o.run = args.Value();
    } else if (arg == "--security") {
      setenv("SWARM_SECURITY", args.Value().c_str(), 1);  // every participant reads it
    } else if (arg == "--domain") {
      o.domain = in(args.Number(), 0, 230);
    } else if (arg == "--steps") {
      o.steps = args.Number();
    } else if (arg == "--seed") {
      o.seed = args.Number();
      o.has_seed = true;
    } else if (arg == "--set") {
      o.set.push_back(args.Value());
    } else if (arg == "--resume") {
      o.learner.resume = true;
    } else if (arg == "--quiet") {
      spdlog::set_level(spdlog::level::warn);
    } else {
      args.Usage("unknown option " + arg);
    }
  }
  if (o.config.empty()) args.Usage("--config is required");
  if (o.scenario.empty()) args.Usage("--scenario is required");
  if (o.learner.run_dir.empty()) args.Usage("--run-dir is required");
  const std::filesystem::path dir(o.learner.run_dir);
  if (o.run.empty()) o.run = dir.filename().string();
  if (o.run.empty()) o.run = dir.parent_path().filename().string();
  if (o.run.empty()) args.Usage("--run is required when --run-dir has no name");
  return o;
}

swarm::LearnerResult TrainWithThreads(const Options& opt, const swarm::TrainConfig& config,
                                      const swarm::Scenario& scenario) {
  const swarm::Scenario trained = swarm::TrainingScenario(scenario);
  swarm::LocalActors actors(trained, config, opt.local_actors);
  swarm::LearnerOptions run = opt.learner;
  run.obs_size = actors.obs_size(), run.act_size = actors.act_size();
  run.sync_actors = actors.count();
  run.on_start = [&](int64_t steps) { actors.Start(steps); };
  run.on_stop = [&] { actors.Stop(); };
  const auto trainer = swarm::MakeTrainer(config, run.obs_size, run.act_size, config.seed());
  return swarm::RunLearner(config, scenario, trainer.get(), actors.channel(), run);
}

swarm::LearnerResult TrainOverDds(const Options& opt, const swarm::TrainConfig& config,
                                  const swarm::Scenario& scenario) {
  swarm::RunSpec spec;
  spec.run_id = opt.run;
  spec.learner = std::random_device{}() * 0x100000000ULL + std::random_device{}();
  spec.obs_size = swarm::ObservationSize(scenario);
  spec.scenario = swarm::TrainingScenario(scenario);  // what the actors' worlds fly
  spec.config = config;
  swarm::log::Init("swarm_learner", spec.learner, spdlog::default_logger()->level());
  auto channel = std::make_unique<swarm::DdsLearnerChannel>(spec, opt.domain);
  spdlog::info("run {} on DDS domain {}, partition {} ({}{}; malloc: {})", opt.run, opt.domain,
               swarm::PartitionOf(opt.run),
               channel->loopback_default() ? "built-in loopback configuration" : "CYCLONEDDS_URI",
               channel->security().empty() ? "" : ", DDS Security from " + channel->security(),
               swarm::Allocator());
  swarm::LearnerOptions run = opt.learner;
  run.obs_size = spec.obs_size, run.act_size = spec.act_size;
  run.heartbeats = true;
  const auto trainer = swarm::MakeTrainer(config, run.obs_size, run.act_size, config.seed());
  const swarm::LearnerResult r =
      swarm::RunLearner(config, scenario, trainer.get(), channel.get(), run);
  // Everything is written: the DDS shutdown gets 5 s, then the process exits without it.
  if (!swarm::CloseWithin(std::move(channel), std::chrono::seconds(5))) {
    if (!r.ok) spdlog::error("{}", r.error);
    spdlog::error("the DDS shutdown did not finish in 5 s; exiting");
    std::_Exit(r.ok ? 0 : 1);
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt = Parse(argc, argv);
  swarm::TrainConfig config;
  swarm::Scenario scenario;
  try {
    config = swarm::LoadTrainConfig(opt.config, opt.set);
    scenario = swarm::LoadScenario(opt.scenario);
  } catch (const swarm::ConfigError& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  if (opt.has_seed) config.set_seed(opt.seed);
  if (opt.local_actors == 0 && config.synchronous() && opt.learner.sync_actors == 0) {
    spdlog::error("{}: synchronous over DDS needs --actors N, the actors that make up one version",
                  opt.config);
    return 1;
  }
  opt.learner.steps = opt.steps >= 0 ? opt.steps : config.total_steps();
  opt.learner.stop = &g_stop;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  swarm::LearnerResult r;
  try {
    r = opt.local_actors > 0 ? TrainWithThreads(opt, config, scenario)
                             : TrainOverDds(opt, config, scenario);
  } catch (const swarm::dds::DdsError& e) {
    spdlog::error("DDS: {}", e.what());
    return 1;
  }
  if (!r.ok) spdlog::error("{}", r.error);
  return r.ok ? 0 : 1;
}
