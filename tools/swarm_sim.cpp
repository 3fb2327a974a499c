// swarm_sim: runs episodes of a scenario with a controller, prints progress, and writes
// per-episode metrics (JSON) and optionally a replay (protobuf).
#include <chrono>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "common/cli.h"
#include "common/policy.h"
#include "idl/replay.pb.h"
#include "learner/checkpoint.h"
#include "learner/trainer.h"
#include "world/metrics.h"
#include "world/scenario.h"
#include "world/scripted.h"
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
  --log-level LEVEL       trace, debug, info (default), warn, error or off
  --quiet                 no progress lines (--log-level warn)
  --help                  this text
)";

struct Options {
  std::string scenario, controller = "scripted", distance, metrics, replay, policy;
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

void RecordGeometry(const swarm::World& world, swarm::ReplayEpisode* ep) {
  for (const auto& o : world.obstacles()) {
    swarm::ReplayObstacle* r = ep->add_obstacles();
    r->set_shape(o.geom.shape);
    auto* c = r->mutable_center();
    c->set_x(o.geom.center.x), c->set_y(o.geom.center.y), c->set_z(o.geom.center.z);
    auto* s = r->mutable_size();
    s->set_x(2 * o.geom.half.x), s->set_y(2 * o.geom.half.y), s->set_z(2 * o.geom.half.z);
    r->set_moving(o.moving);
  }
}

void RecordFrame(const swarm::World& world, swarm::ReplayEpisode* ep) {
  swarm::ReplayFrame* f = ep->add_frames();
  f->set_step(world.step());
  for (const auto& p : world.agent_positions())
    f->add_agents(p.x), f->add_agents(p.y), f->add_agents(p.z);
  for (const auto& p : world.target_positions())
    f->add_targets(p.x), f->add_targets(p.y), f->add_targets(p.z);
  for (const auto& o : world.obstacles())
    if (o.moving)
      f->add_moving_obstacles(o.geom.center.x), f->add_moving_obstacles(o.geom.center.y),
          f->add_moving_obstacles(o.geom.center.z);
  const auto pos = world.agent_positions();
  const float dc = world.scenario().sensing().comm_radius();
  for (int a = 0; a < world.num_agents(); ++a)
    for (int b = a + 1; b < world.num_agents(); ++b)
      if (swarm::Distance(pos[a], pos[b]) <= dc) f->add_edges(a), f->add_edges(b);
  for (int c : world.agent_cluster()) f->add_cluster(c);
}

// What a run plays: the scenario, and the policy of a checkpoint (null: scripted).
struct Inputs {
  swarm::Scenario scenario;
  swarm::TrainConfig config;
  std::shared_ptr<swarm::PolicySnapshot> snapshot;
};

std::optional<Inputs> Load(const Options& opt) {
  Inputs in;
  try {
    if (!opt.policy.empty()) {
      const swarm::CheckpointState st = swarm::ReadCheckpoint(opt.policy);
      in.snapshot = swarm::PolicyFromCheckpoint(st);
      if (!in.snapshot) {
        spdlog::error("{}: the checkpoint's weights do not match its config", opt.policy);
        return std::nullopt;
      }
      in.config = st.config();
      in.scenario = st.scenario();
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

// Plays the episodes; each one's metrics, and its frames into `replay` when not null.
class Episodes {
 public:
  Episodes(const Options& opt, const Inputs& in, swarm::GaussianPolicy* policy,
           swarm::Rng* policy_rng, swarm::World* world)
      : opt_(opt), in_(in), policy_(policy), rng_(policy_rng), world_(*world) {}

  std::vector<swarm::EpisodeResult> Run(swarm::Replay* replay) {
    const int n = world_.num_agents();
    actions_.resize(swarm::kActionSize * n), logp_.resize(n), rewards_.resize(n);
    obs_.resize(static_cast<size_t>(n) * world_.obs_size());
    std::vector<swarm::EpisodeResult> results;
    for (int e = 0; e < opt_.episodes; ++e) {
      if (e > 0) world_.Reset();
      if (policy_ && policy_->recurrent()) policy_->ResetState(n);  // memory starts empty
      swarm::ReplayEpisode* ep = replay ? replay->add_episodes() : nullptr;
      if (ep != nullptr) {
        ep->set_episode(e);
        RecordGeometry(world_, ep);
        RecordFrame(world_, ep);
      }
      results.push_back(Play(e, ep));
      spdlog::info("{}", results.back().ToJson());
    }
    const double secs = Seconds();
    spdlog::info("{} steps in {:.2f}s; geodesic fields: {} updates, {:.1f}% of the time",
                 total_steps_, secs, world_.geodesic_updates(),
                 100.0 * world_.geodesic_seconds() / std::max(secs, 1e-9));
    return results;
  }

 private:
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

  swarm::EpisodeResult Play(int e, swarm::ReplayEpisode* ep) {
    const int n = world_.num_agents();
    const int64_t all_steps = static_cast<int64_t>(opt_.episodes) * in_.scenario.episode_steps();
    swarm::EpisodeMetrics metrics;
    metrics.Begin(world_, e);
    for (bool done = false; !done;) {
      if (policy_) {
        world_.Observe(obs_);
        policy_->Act(obs_, n, rng_, true, actions_, logp_);
      } else {
        swarm::ScriptedActions(world_, actions_);
      }
      done = world_.Step(actions_, obs_, rewards_);
      metrics.Record(world_);
      if (ep != nullptr) RecordFrame(world_, ep);
      if (++total_steps_ % 300 == 0 || done) {
        const double rate = total_steps_ / std::max(Seconds(), 1e-9);
        spdlog::info(
            "episode {}/{}  step {}/{}  {:.0f} steps/s ({:.0f} agent-steps/s)  surround {:.2f}  "
            "components {}  ETA {:.0f}s",
            e + 1, opt_.episodes, world_.step(), in_.scenario.episode_steps(), rate, rate * n,
            swarm::SurroundFraction(world_), world_.num_components(),
            (all_steps - total_steps_) / std::max(rate, 1e-9));
      }
    }
    return metrics.Finish(world_);
  }

  const Options& opt_;
  const Inputs& in_;
  swarm::GaussianPolicy* policy_;
  swarm::Rng* rng_;
  swarm::World& world_;
  std::vector<float> actions_, logp_, obs_, rewards_;
  int64_t total_steps_ = 0;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

bool Save(const std::string& path, const std::string& bytes) {
  const std::string error = swarm::WriteFileAtomically(path, bytes);
  if (!error.empty()) spdlog::error("{}", error);
  return error.empty();
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = Parse(argc, argv);
  const std::optional<Inputs> in = Load(opt);
  if (!in) return 1;
  swarm::World world(in->scenario, in->scenario.seed());
  std::unique_ptr<swarm::GaussianPolicy> policy;
  swarm::Rng policy_rng(in->scenario.seed());
  if (in->snapshot) {
    policy = std::make_unique<swarm::GaussianPolicy>(world.obs_size(), swarm::kActionSize,
                                                     in->config.network(), &policy_rng,
                                                     in->config.algorithm() == swarm::SAC);
    if (!policy->Load(*in->snapshot)) {
      spdlog::error("{}: the policy expects other observations than {} gives", opt.policy,
                    in->scenario.name());
      return 1;
    }
  }
  swarm::Replay replay;
  if (!opt.replay.empty()) *replay.mutable_scenario() = in->scenario;
  const std::vector<swarm::EpisodeResult> results =
      Episodes(opt, *in, policy.get(), &policy_rng, &world)
          .Run(opt.replay.empty() ? nullptr : &replay);
  if (!opt.metrics.empty()) {
    std::ostringstream out;
    out << "[\n";
    for (size_t i = 0; i < results.size(); ++i)
      out << "  " << results[i].ToJson() << (i + 1 < results.size() ? ",\n" : "\n");
    out << "]\n";
    if (!Save(opt.metrics, out.str())) return 1;
  }
  if (!opt.replay.empty() && !Save(opt.replay, replay.SerializeAsString())) return 1;
  return 0;
}
