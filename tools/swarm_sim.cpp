// swarm_sim: runs episodes of a scenario with a controller, prints progress, and writes
// per-episode metrics (JSON) and optionally a replay (protobuf) and the policy's inputs and
// outputs (--policy-io).
#include <bit>
#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "common/cli.h"
#include "idl/replay.pb.h"
#include "tools/controller.h"
#include "tools/replay.h"
#include "world/metrics.h"
#include "world/scenario.h"
#include "world/world.h"

namespace {

constexpr const char* kUsage = R"(usage: swarm_sim --scenario FILE [options]

Runs episodes of a scenario and reports how the swarm did.

  --scenario FILE         scenario in protobuf text format (scenarios/*.pbtxt)
  --controller NAME       scripted (default)
  --policy CHECKPOINT     run the policy of a learner checkpoint (deterministic actions)
                          instead of the scripted controller; --scenario defaults to the
                          checkpoint's
  --distance METRIC       geodesic | euclidean (default: the scenario's)
  --episodes N            episodes to run (default 1)
  --seed S                seed (default: the scenario's); episode i of a run uses the world
                          seeded with S and resets it i times
  --metrics OUT.json      write one JSON object per episode, as a JSON array
  --replay OUT.pb         write a replay: geometry once per episode, then every step
  --policy-io OUT.bin     write what the controller was fed and what it answered, every
                          step (held in memory until the run ends), little-endian:
                          header "swarmpio", then int32 version (1), obs_size, act_size,
                          agents, memory_size (the LSTM's width; 0: feed-forward or
                          scripted); then per step int32 episode, int32 step (0: the
                          episode starts, a recurrent policy's state is zero), float32
                          raw observations [agents][obs_size], float32 actions
                          [agents][act_size], agents in the policy's row order
  --log-level LEVEL       trace, debug, info (default), warn, error or off
  --quiet                 no progress lines (--log-level warn)
  --help                  this text
)";

struct Options {
  std::string scenario, controller = "scripted", distance, metrics, replay, policy, policy_io;
  int episodes = 1;
  bool has_seed = false;
  uint64_t seed = 0;
};

Options Parse(int argc, char** argv) {
  Options o;
  swarm::Args args(argc, argv, "swarm_sim", kUsage);
  while (args.Next()) {
    const std::string& arg = args.arg();
    if (arg == "--scenario") {
      o.scenario = args.Value();
    } else if (arg == "--policy") {
      o.policy = args.Value();
    } else if (arg == "--controller") {
      o.controller = args.Value();
    } else if (arg == "--distance") {
      o.distance = args.Value();
    } else if (arg == "--episodes") {
      o.episodes = static_cast<int>(args.Number());
    } else if (arg == "--seed") {
      o.seed = args.Number();
      o.has_seed = true;
    } else if (arg == "--metrics") {
      o.metrics = args.Value();
    } else if (arg == "--replay") {
      o.replay = args.Value();
    } else if (arg == "--policy-io") {
      o.policy_io = args.Value();
    } else if (arg == "--quiet") {
      spdlog::set_level(spdlog::level::warn);
    } else {
      args.Usage("unknown option " + arg);
    }
  }
  if (o.scenario.empty() && o.policy.empty()) args.Usage("--scenario is required");
  if (o.controller != "scripted") args.Usage("unknown controller '" + o.controller + "'");
  if (!o.distance.empty() && o.distance != "geodesic" && o.distance != "euclidean")
    args.Usage("--distance must be geodesic or euclidean, got '" + o.distance + "'");
  if (o.episodes < 1) args.Usage("--episodes must be at least 1");
  return o;
}

// What a run plays: the scenario, and the policy of a checkpoint (none: scripted).
struct Inputs {
  swarm::Scenario scenario;
  std::optional<swarm::CheckpointPolicy> policy;
};

std::optional<Inputs> Load(const Options& opt) {
  Inputs in;
  try {
    if (!opt.policy.empty()) {
      in.policy = swarm::ReadCheckpointPolicy(opt.policy);
      in.scenario = in.policy->scenario;
    }
    if (!opt.scenario.empty()) in.scenario = swarm::LoadScenario(opt.scenario);
  } catch (const std::runtime_error& e) {  // ConfigError, CheckpointError
    spdlog::error("{}", e.what());
    return std::nullopt;
  }
  if (opt.distance == "geodesic") in.scenario.set_distance(swarm::GEODESIC);
  if (opt.distance == "euclidean") in.scenario.set_distance(swarm::EUCLIDEAN);
  if (opt.has_seed) in.scenario.set_seed(opt.seed);
  return in;
}

// --policy-io's file (its layout in kUsage): the header, then Record appends one step.
class PolicyIoRecorder {
 public:
  static_assert(std::endian::native == std::endian::little, "--policy-io writes little-endian");

  PolicyIoRecorder(const swarm::World& world, int act_size, int memory_size) : bytes_("swarmpio") {
    for (int32_t v : {1, world.obs_size(), act_size, world.num_agents(), memory_size}) Append(v);
  }
  void Record(const swarm::World& world, std::span<const float> obs,
              std::span<const float> actions) {
    if (world.step() == 0) ++episode_;
    Append(episode_);
    Append(static_cast<int32_t>(world.step()));
    Append(obs);
    Append(actions);
  }
  const std::string& bytes() const { return bytes_; }

 private:
  void Append(int32_t v) { bytes_.append(reinterpret_cast<const char*>(&v), sizeof v); }
  void Append(std::span<const float> v) {
    bytes_.append(reinterpret_cast<const char*>(v.data()), v.size_bytes());
  }

  std::string bytes_;
  int32_t episode_ = -1;
};

// Plays the episodes with progress lines; each one's metrics, and its frames into `replay`
// when not null.
std::vector<swarm::EpisodeResult> Run(const Options& opt, swarm::Controller* controller,
                                      swarm::World* world, swarm::Replay* replay) {
  const auto start = std::chrono::steady_clock::now();
  auto seconds = [&start] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const int n = world->num_agents(), steps = world->scenario().episode_steps();
  const int64_t all_steps = static_cast<int64_t>(opt.episodes) * steps;
  int64_t total_steps = 0;
  std::vector<swarm::EpisodeResult> results;
  for (int e = 0; e < opt.episodes; ++e) {
    if (e > 0) world->Reset();
    swarm::ReplayEpisode* ep = replay ? replay->add_episodes() : nullptr;
    if (ep != nullptr) {
      ep->set_episode(e);
      swarm::RecordGeometry(*world, ep);
      swarm::RecordFrame(*world, ep);
    }
    results.push_back(swarm::PlayEpisode(world, controller, e, [&](const swarm::World& w) {
      if (ep != nullptr) swarm::RecordFrame(w, ep);
      if (++total_steps % 300 == 0 || w.step() >= steps) {
        const double rate = total_steps / std::max(seconds(), 1e-9);
        spdlog::info(
            "episode {}/{}  step {}/{}  {:.0f} steps/s ({:.0f} agent-steps/s)  surround {:.2f}  "
            "components {}  ETA {:.0f}s",
            e + 1, opt.episodes, w.step(), steps, rate, rate * n, swarm::SurroundFraction(w),
            w.num_components(), (all_steps - total_steps) / std::max(rate, 1e-9));
      }
    }));
    spdlog::info("{}", results.back().ToJson());
  }
  const double secs = seconds();
  spdlog::info("{} steps in {:.2f}s; geodesic fields: {} updates, {:.1f}% of the time", total_steps,
               secs, world->geodesic_updates(),
               100.0 * world->geodesic_seconds() / std::max(secs, 1e-9));
  return results;
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = Parse(argc, argv);
  const std::optional<Inputs> in = Load(opt);
  if (!in) return 1;
  swarm::World world(in->scenario, in->scenario.seed());
  std::optional<swarm::Controller> controller;
  try {
    controller.emplace(in->policy ? &*in->policy : nullptr, world);
  } catch (const std::runtime_error& e) {  // the policy cannot observe this scenario
    spdlog::error("{}", e.what());
    return 1;
  }
  std::optional<PolicyIoRecorder> io;
  if (!opt.policy_io.empty()) {
    io.emplace(world, swarm::kActionSize,
               in->policy ? in->policy->config.network().lstm_size() : 0);
    controller->set_act_observer([&io](const swarm::World& w, std::span<const float> obs,
                                       std::span<const float> act) { io->Record(w, obs, act); });
  }
  swarm::Replay replay;
  if (!opt.replay.empty()) *replay.mutable_scenario() = in->scenario;
  const std::vector<swarm::EpisodeResult> results =
      Run(opt, &*controller, &world, opt.replay.empty() ? nullptr : &replay);
  if (!opt.metrics.empty()) {
    std::ostringstream out;
    out << "[\n";
    for (size_t i = 0; i < results.size(); ++i)
      out << "  " << results[i].ToJson() << (i + 1 < results.size() ? ",\n" : "\n");
    out << "]\n";
    if (!swarm::WriteFileAtomicallyOrLog(opt.metrics, out.str())) return 1;
  }
  if (!opt.replay.empty() &&
      !swarm::WriteFileAtomicallyOrLog(opt.replay, swarm::SealReplay(replay)))
    return 1;
  if (io && !swarm::WriteFileAtomicallyOrLog(opt.policy_io, io->bytes())) return 1;
  return 0;
}
