// swarm_actor: one actor process. It joins the run's DDS partition, reads the RunSpec the
// learner publishes (scenario, config), builds its worlds, waits for weights and streams
// trajectory fragments back, with a heartbeat every second. Every replica starts with the
// same command line: its identity is a random 64-bit incarnation id drawn at start.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

#include "actor/actor.h"
#include "actor/heartbeat.h"
#include "common/allocator.h"
#include "common/cli.h"
#include "common/dds/channel.h"
#include "learner/config.h"
#include "world/scenario.h"

namespace {

constexpr const char* kUsage =
    R"(usage: swarm_actor [options]

Simulates the scenario of a swarm_learner run and streams trajectories to it over DDS.
Waits for the learner if it is not there yet, and again if it goes away.

  --run ID        the learner's run id (its --run; default "default")
  --domain D      DDS domain id (default 0)
  --security DIR  DDS Security identity directory (./swarm certs; default:
                  $SWARM_SECURITY, none when unset)
  --envs E        worlds in this process (default: the run config's envs_per_actor)
  --seed S        seed of the worlds and the action noise (default: random)
  --status FILE   write {"steps", "fragments", "policy_version", "learner_present", ...} as
                  JSON to FILE every second (atomically: a temp file, then rename), for
                  health checks
  --log-level L   trace, debug, info (default), warn, error or off
  --quiet         warnings and errors only (--log-level warn)
  --help          this text

DDS: without CYCLONEDDS_URI every process binds the loopback interface, multicast off;
set CYCLONEDDS_URI to a Cyclone XML configuration to reach a learner on another host.
)";

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct Options {
  std::string run = "default", status_path;
  int domain = 0, envs = 0;
  bool has_seed = false;
  uint64_t seed = 0;
};

Options Parse(int argc, char** argv) {
  Options o;
  swarm::Args args(argc, argv, "swarm_actor", kUsage);
  while (args.Next()) {
    const std::string& arg = args.arg();
    if (arg == "--run") {
      o.run = args.Value();
    } else if (arg == "--security") {
      setenv("SWARM_SECURITY", args.Value().c_str(), 1);  // every participant reads it
    } else if (arg == "--domain") {
      o.domain = static_cast<int>(args.Number());
      if (o.domain > 230) args.Usage("--domain must be in [0, 230]");
    } else if (arg == "--envs") {
      o.envs = static_cast<int>(args.Number());
      if (o.envs < 1 || o.envs > 1024) args.Usage("--envs must be in [1, 1024]");
    } else if (arg == "--seed") {
      o.seed = args.Number();
      o.has_seed = true;
    } else if (arg == "--status") {
      o.status_path = args.Value();
    } else if (arg == "--quiet") {
      spdlog::set_level(spdlog::level::warn);
    } else {
      args.Usage("unknown option " + arg);
    }
  }
  return o;
}

// Joins the run, waits for weights, then simulates until stopped.
void Serve(const Options& opt, uint64_t incarnation, uint64_t seed) {
  const auto started = std::chrono::steady_clock::now();
  // A RunSpec whose scenario or configuration a file could not hold is refused, as the
  // learner refuses such a file.
  swarm::DdsActorChannel channel(opt.run, incarnation, opt.domain, [](const swarm::RunSpec& s) {
    swarm::ValidateScenario(s.scenario, nullptr);
    swarm::ValidateTrainConfig(s.config, nullptr);
    if (s.obs_size != swarm::ObservationSize(s.scenario))
      throw std::invalid_argument(fmt::format("obs_size {} is not the scenario's ({})", s.obs_size,
                                              swarm::ObservationSize(s.scenario)));
  });
  spdlog::info("waiting for run {} on DDS domain {} (malloc: {})", opt.run, opt.domain,
               swarm::Allocator());
  swarm::RunSpec spec;
  if (!channel.WaitRunSpec(&spec, g_stop)) return;
  // The newest weights (transient-local: a late joiner gets them at once).
  const auto first = channel.WaitPolicy(0);
  if (!first) return;
  spdlog::info("weights v{} after {:.0f} ms", first->version,
               std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started)
                   .count());
  if (opt.envs > 0) spec.config.set_envs_per_actor(opt.envs);
  swarm::Actor actor(spec.scenario, spec.config, incarnation, seed, &channel);
  spdlog::info("run {}, scenario {}, {} worlds, {} agents", opt.run, spec.scenario.name(),
               actor.envs(), actor.agents());
  std::atomic<bool> done{false};
  std::thread stopper([&] {
    while (!g_stop && !done) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    channel.Close();  // wakes the actor wherever it waits
  });
  // Joined however Run ends, so that a DDS error reaches main's handler, not std::terminate.
  struct Join {
    std::atomic<bool>& done;
    std::thread& thread;
    ~Join() {
      done = true;
      thread.join();
    }
  } join{done, stopper};
  swarm::Heartbeat heartbeat(actor, &channel, opt.status_path);
  actor.Run(g_stop);
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = Parse(argc, argv);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::random_device rd;
  const uint64_t incarnation = (static_cast<uint64_t>(rd()) << 32 | rd()) | 1;  // never 0
  const uint64_t seed = opt.has_seed ? opt.seed : static_cast<uint64_t>(rd()) << 32 | rd();
  swarm::log::Init("swarm_actor", incarnation, spdlog::default_logger()->level());
  try {
    Serve(opt, incarnation, seed);
  } catch (const swarm::dds::DdsError& e) {
    spdlog::error("DDS: {}", e.what());
    return 1;
  }
  return 0;
}
