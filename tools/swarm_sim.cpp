// swarm_sim: runs episodes of a scenario with a controller, prints progress, and writes
// per-episode metrics (JSON) and optionally a replay (protobuf).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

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
  --quiet                 no progress lines
  --help                  this text
)";

struct Options {
  std::string scenario, controller = "scripted", distance, metrics, replay, policy;
  int episodes = 1;
  bool has_seed = false, quiet = false;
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
      o.quiet = true;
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

}  // namespace

int main(int argc, char** argv) {
  const Options opt = Parse(argc, argv);
  swarm::Scenario scenario;
  std::shared_ptr<swarm::PolicySnapshot> snapshot;
  swarm::TrainConfig train_config;
  try {
    if (!opt.policy.empty()) {
      const swarm::CheckpointState st = swarm::ReadCheckpoint(opt.policy);
      snapshot = swarm::PolicyFromCheckpoint(st);
      if (!snapshot) {
        std::fprintf(stderr, "swarm_sim: %s: the checkpoint's weights do not match its config\n",
                     opt.policy.c_str());
        return 1;
      }
      train_config = st.config();
      scenario = st.scenario();
    }
    if (!opt.scenario.empty()) scenario = swarm::LoadScenario(opt.scenario);
  } catch (const swarm::ConfigError& e) {
    std::fprintf(stderr, "swarm_sim: %s\n", e.what());
    return 1;
  } catch (const swarm::CheckpointError& e) {
    std::fprintf(stderr, "swarm_sim: %s\n", e.what());
    return 1;
  }
  if (opt.distance == "geodesic") scenario.set_distance(swarm::GEODESIC);
  if (opt.distance == "euclidean") scenario.set_distance(swarm::EUCLIDEAN);
  if (opt.has_seed) scenario.set_seed(opt.seed);

  swarm::World world(scenario, scenario.seed());
  const int n = world.num_agents();
  std::unique_ptr<swarm::GaussianPolicy> policy;
  swarm::Rng policy_rng(scenario.seed());
  if (snapshot) {
    policy = std::make_unique<swarm::GaussianPolicy>(world.obs_size(), 3, train_config.network(),
                                                     &policy_rng,
                                                     train_config.algorithm() == swarm::SAC);
    if (!policy->Load(*snapshot)) {
      std::fprintf(stderr, "swarm_sim: %s: the policy expects other observations than %s gives\n",
                   opt.policy.c_str(), scenario.name().c_str());
      return 1;
    }
  }
  std::vector<float> logp(n);
  std::vector<float> actions(3 * n), obs(static_cast<size_t>(n) * world.obs_size()), rewards(n);
  swarm::Replay replay;
  if (!opt.replay.empty()) *replay.mutable_scenario() = scenario;
  std::vector<swarm::EpisodeResult> results;
  // On a terminal the progress line rewrites itself; in a log each report is a line.
  const bool tty = isatty(2);
  const char* end_line = tty ? "   " : "\n";
  const auto start = std::chrono::steady_clock::now();
  int64_t total_steps = 0;
  const int64_t all_steps = static_cast<int64_t>(opt.episodes) * scenario.episode_steps();
  for (int e = 0; e < opt.episodes; ++e) {
    if (e > 0) world.Reset();
    if (policy && policy->recurrent()) policy->ResetState(n);  // memory starts empty
    swarm::ReplayEpisode* ep = nullptr;
    if (!opt.replay.empty()) {
      ep = replay.add_episodes();
      ep->set_episode(e);
      RecordGeometry(world, ep);
      RecordFrame(world, ep);
    }
    swarm::EpisodeMetrics metrics;
    metrics.Begin(world, e);
    bool done = false;
    while (!done) {
      if (policy) {
        world.Observe(obs);
        policy->Act(obs, n, &policy_rng, true, actions, logp);
      } else {
        swarm::ScriptedActions(world, actions);
      }
      done = world.Step(actions, obs, rewards);
      metrics.Record(world);
      if (ep != nullptr) RecordFrame(world, ep);
      ++total_steps;
      if (!opt.quiet && (total_steps % 300 == 0 || done)) {
        const double secs =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const double rate = total_steps / std::max(secs, 1e-9);
        std::fprintf(stderr,
                     "%sepisode %d/%d  step %d/%d  %.0f steps/s (%.0f agent-steps/s)  "
                     "surround %.2f  components %d  ETA %.0fs%s",
                     tty ? "\r" : "", e + 1, opt.episodes, world.step(), scenario.episode_steps(),
                     rate, rate * n, swarm::SurroundFraction(world), world.num_components(),
                     (all_steps - total_steps) / std::max(rate, 1e-9), end_line);
      }
    }
    results.push_back(metrics.Finish(world));
    if (!opt.quiet)
      std::fprintf(stderr, "%s%s\n", tty ? "\n" : "", results.back().ToJson().c_str());
  }
  if (!opt.quiet) {
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr, "%lld steps in %.2fs; geodesic fields: %lld updates, %.1f%% of the time\n",
                 static_cast<long long>(total_steps), secs,
                 static_cast<long long>(world.geodesic_updates()),
                 100.0 * world.geodesic_seconds() / std::max(secs, 1e-9));
  }
  if (!opt.metrics.empty()) {
    std::ofstream out(opt.metrics + ".tmp");
    out << "[\n";
    for (size_t i = 0; i < results.size(); ++i)
      out << "  " << results[i].ToJson() << (i + 1 < results.size() ? ",\n" : "\n");
    out << "]\n";
    out.close();
    if (!out || std::rename((opt.metrics + ".tmp").c_str(), opt.metrics.c_str()) != 0) {
      std::fprintf(stderr, "swarm_sim: cannot write %s\n", opt.metrics.c_str());
      return 1;
    }
  }
  if (!opt.replay.empty()) {
    std::ofstream out(opt.replay + ".tmp", std::ios::binary);
    if (!replay.SerializeToOstream(&out) || (out.close(), !out) ||
        std::rename((opt.replay + ".tmp").c_str(), opt.replay.c_str()) != 0) {
      std::fprintf(stderr, "swarm_sim: cannot write %s\n", opt.replay.c_str());
      return 1;
    }
  }
  return 0;
}
