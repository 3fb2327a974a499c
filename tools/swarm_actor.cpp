// swarm_actor: one actor process. It joins the run's DDS partition, reads the RunSpec the
// learner publishes (scenario, config), builds its worlds, waits for weights and streams
// trajectory fragments back, with a heartbeat every second. Every replica starts with the
// same command line: its identity is a random 64-bit incarnation id drawn at start.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <thread>

#include "actor/actor.h"
#include "common/cli.h"
#include "common/dds/transport.h"

namespace {

constexpr const char* kUsage =
    R"(usage: swarm_actor [options]

Simulates the scenario of a swarm_learner run and streams trajectories to it over DDS.
Waits for the learner if it is not there yet, and again if it goes away.

  --run ID        the learner's run id (its --run; default "default")
  --domain D      DDS domain id (default 0)
  --envs E        worlds in this process (default: the run config's envs_per_actor)
  --seed S        seed of the worlds and the action noise (default: random)
  --status FILE   write {"steps", "fragments", "policy_version", "learner_present", ...} as
                  JSON to FILE every second (atomically: a temp file, then rename), for
                  health checks
  --quiet         no progress lines
  --help          this text

DDS: without CYCLONEDDS_URI every process binds the loopback interface, multicast off;
set CYCLONEDDS_URI to a Cyclone XML configuration to reach a learner on another host.
)";

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

// Writes the actor's counters to `path` through a temp file and a rename, so that a reader
// never sees half a file. False when it could not.
bool WriteStatus(const std::string& path, uint64_t incarnation, const swarm::ActorInfo& a,
                 bool learner_present, double elapsed_s) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (f == nullptr) return false;
  std::fprintf(
      f,
      "{\"incarnation\": \"%016llx\", \"steps\": %llu, \"steps_per_second\": %.1f, "
      "\"fragments\": %llu, \"policy_version\": %lld, \"learner_present\": %s, "
      "\"elapsed_s\": %.1f}\n",
      static_cast<unsigned long long>(incarnation), static_cast<unsigned long long>(a.steps),
      a.steps_per_second, static_cast<unsigned long long>(a.fragments),
      static_cast<long long>(a.policy_version), learner_present ? "true" : "false", elapsed_s);
  const bool ok = std::fclose(f) == 0;
  std::error_code ec;
  if (ok) std::filesystem::rename(tmp, path, ec);
  return ok && !ec;
}

}  // namespace

int main(int argc, char** argv) {
  std::string run = "default", status_path;
  int domain = 0, envs = 0;
  bool quiet = false, has_seed = false;
  uint64_t seed = 0;
  swarm::Args args(argc, argv, "swarm_actor", kUsage);
  while (args.Next()) {
    const std::string& arg = args.arg();
    if (arg == "--run") {
      run = args.Value();
    } else if (arg == "--domain") {
      domain = static_cast<int>(args.Number());
      if (domain > 230) args.Usage("--domain must be in [0, 230]");
    } else if (arg == "--envs") {
      envs = static_cast<int>(args.Number());
      if (envs < 1 || envs > 1024) args.Usage("--envs must be in [1, 1024]");
    } else if (arg == "--seed") {
      seed = args.Number();
      has_seed = true;
    } else if (arg == "--status") {
      status_path = args.Value();
    } else if (arg == "--quiet") {
      quiet = true;
    } else {
      args.Usage("unknown option " + arg);
    }
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  const auto started = std::chrono::steady_clock::now();
  std::random_device rd;
  const uint64_t incarnation = (static_cast<uint64_t>(rd()) << 32 | rd()) | 1;  // never 0
  if (!has_seed) seed = static_cast<uint64_t>(rd()) << 32 | rd();
  try {
    swarm::DdsActorTransport transport(run, incarnation, domain);
    if (!quiet)
      std::fprintf(stderr, "swarm_actor %016llx: waiting for run %s on DDS domain %d\n",
                   static_cast<unsigned long long>(incarnation), run.c_str(), domain);
    swarm::RunSpec spec;
    if (!transport.WaitRunSpec(&spec, g_stop)) return 0;
    // The newest weights (transient-local: a late joiner gets them at once).
    const auto first = transport.WaitPolicy(0);
    if (!first) return 0;
    if (!quiet)
      std::fprintf(
          stderr, "swarm_actor %016llx: weights v%lld after %.0f ms\n",
          static_cast<unsigned long long>(incarnation), static_cast<long long>(first->version),
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started)
              .count());
    swarm::TrainConfig config = spec.config;
    if (envs > 0) config.set_envs_per_actor(envs);
    swarm::Actor actor(spec.scenario, config, incarnation, seed, &transport);
    if (!quiet)
      std::fprintf(stderr, "swarm_actor %016llx: run %s, scenario %s, %d worlds, %d agents\n",
                   static_cast<unsigned long long>(incarnation), run.c_str(),
                   spec.scenario.name().c_str(), actor.envs(), actor.agents());
    // Heartbeats and progress from a side thread; the actor loop runs here.
    std::atomic<bool> done{false};
    std::thread beat([&] {
      auto last = std::chrono::steady_clock::now();
      int64_t last_steps = 0;
      int tick = 0;
      while (!done) {
        std::this_thread::sleep_for(std::chrono::milliseconds(250));
        const auto now = std::chrono::steady_clock::now();
        if (now - last < std::chrono::seconds(1)) continue;
        swarm::ActorInfo a;
        a.steps = actor.steps();
        a.steps_per_second =
            (a.steps - last_steps) / std::chrono::duration<double>(now - last).count();
        a.policy_version = actor.policy_version();
        a.fragments = actor.fragments();
        a.envs = actor.envs();
        a.agents = actor.agents();
        last = now;
        last_steps = static_cast<int64_t>(a.steps);
        try {
          transport.Heartbeat(a);
        } catch (const swarm::dds::DdsError& e) {
          std::fprintf(stderr, "swarm_actor: heartbeat: %s\n", e.what());
        }
        const bool present = transport.LearnerPresent();
        ++tick;
        if (!status_path.empty() &&
            !WriteStatus(status_path, incarnation, a, present,
                         std::chrono::duration<double>(now - started).count()) &&
            tick % 60 == 1)  // once a minute, not every second
          std::fprintf(stderr, "swarm_actor: cannot write %s\n", status_path.c_str());
        if (!quiet && tick % 10 == 0)
          std::fprintf(stderr,
                       "swarm_actor %016llx: %llu agent-steps, %.0f/s, %llu fragments, policy "
                       "v%lld%s\n",
                       static_cast<unsigned long long>(incarnation),
                       static_cast<unsigned long long>(a.steps), a.steps_per_second,
                       static_cast<unsigned long long>(a.fragments),
                       static_cast<long long>(a.policy_version),
                       present ? "" : "  (waiting for the learner)");
      }
    });
    std::thread stopper([&] {
      while (!g_stop && !done) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      transport.Close();  // wakes the actor wherever it waits
    });
    actor.Run(g_stop);
    done = true;
    beat.join();
    stopper.join();
  } catch (const swarm::dds::DdsError& e) {
    std::fprintf(stderr, "swarm_actor: DDS: %s\n", e.what());
    return 1;
  }
  return 0;
}
