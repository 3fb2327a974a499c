// swarm_replay: reads a replay written by swarm_sim --replay and prints it as CSV, one row
// per agent per step (episode, step, agent, x, y, z, cluster), or draws one episode as a
// picture (top and side views of the trajectories, and the communication-graph components
// over time) with gnuplot, or writes the 3D viewer's page (tools/viewer.h), or prints one
// frame as JSON.
#include <google/protobuf/util/json_util.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>
#include <vector>

#include "common/cli.h"
#include "idl/replay.pb.h"
#include "tools/replay.h"
#include "tools/viewer.h"

namespace {
constexpr const char* kUsage =
    R"(usage: swarm_replay REPLAY.pb [--every N] [--png OUT.png | --html OUT.html |
                    --frame STEP] [--episode E]

Prints a replay as CSV on standard output: episode,step,agent,x,y,z,cluster.
  --every N     only every N-th step (default 1)
  --png OUT     instead, draw episode E (default 0) into OUT.png with gnuplot: top view
                (x-y) and side view (x-z) of the agents' (coloured) and targets' (black)
                paths over the static obstacles (grey; a path breaks where its agent
                respawns), and the number of communication-graph components per step
  --html OUT    instead, write the 3D viewer: one page that plays every episode in a
                browser from disk (three.js inlined; no server, no network): agents
                coloured by sub-swarm (component of the communication graph), their
                links within D_c, trails, targets, obstacles in their shapes, a time
                slider, play/pause/speed, an orbit or top camera, the step's metrics
                (docs/viewer.md)
  --frame STEP  instead, print the frame of episode E at STEP as JSON (agents, targets,
                edges, cluster, surround: the replay's own values)
  --episode E   the episode to draw or print (default 0)
  --log-level L trace, debug, info (default), warn, error or off
  --help        this text
)";

int Components(const swarm::ReplayFrame& f) {
  const int n = f.agents_size() / 3;
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  for (int e = 0; e + 1 < f.edges_size(); e += 2) parent[find(f.edges(e))] = find(f.edges(e + 1));
  int count = 0;
  for (int a = 0; a < n; ++a) count += find(a) == a;
  return count;
}

// Draws episode `episode` (one the replay has) into `png`: top and side views of the paths, and the
// components of the communication graph per step.
int Draw(const swarm::Replay& replay, int episode, const std::string& png) {
  const swarm::ReplayEpisode& ep = replay.episodes(episode);
  const swarm::PlotFolder dir("swarm_replay");
  swarm::WritePaths(replay, ep, dir.path());
  std::ofstream comps(dir.path() / "comp.dat");
  for (const auto& f : ep.frames()) comps << f.step() << " " << Components(f) << "\n";
  comps.close();
  const int n = ep.frames_size() > 0 ? ep.frames(0).agents_size() / 3 : 0;
  const int t = ep.frames_size() > 0 ? ep.frames(0).targets_size() / 3 : 0;
  std::ofstream gp(dir.path() / "plot.gp");
  gp << "set terminal pngcairo size 1800,620 font ',11' noenhanced\nset output '" << png << "'\n"
     << "set multiplot layout 1,3 title '" << replay.scenario().name() << ", episode " << episode
     << ": " << n << " agents, " << t << " targets'\n";
  swarm::PlotPaths(gp, replay, ep, swarm::View::kTop, dir.path(), "top view");
  swarm::PlotPaths(gp, replay, ep, swarm::View::kSide, dir.path(), "side view");
  gp << "set size noratio\nset title 'communication graph'\nset xlabel 'step'\n"
     << "set ylabel 'components'\nset autoscale\nset yrange [0:*]\nplot '"
     << (dir.path() / "comp.dat").string() << "' w l lw 2 lc rgb '#206020'\nunset multiplot\n";
  gp.close();
  if (!swarm::RunGnuplot(dir.path() / "plot.gp")) return 1;
  spdlog::info("wrote {}", png);
  return 0;
}

// Prints the frame of `episode` at `step` as one JSON object.
int PrintFrame(const swarm::Replay& replay, int episode, int step) {
  for (const swarm::ReplayFrame& f : replay.episodes(episode).frames()) {
    if (f.step() != step) continue;
    std::string json;
    google::protobuf::util::JsonPrintOptions options;
    options.always_print_primitive_fields = true;
    if (!google::protobuf::util::MessageToJsonString(f, &json, options).ok()) return 1;
    std::printf("%s\n", json.c_str());
    return 0;
  }
  spdlog::error("episode {} has no frame at step {}", episode, step);
  return 2;
}
}  // namespace

int main(int argc, char** argv) {
  std::string path, png, html;
  int every = 1, episode = 0, frame = -1;
  swarm::Args args(argc, argv, "swarm_replay", kUsage);
  while (args.Next()) {
    const std::string& arg = args.arg();
    if (arg == "--every") {
      every = std::max(1, static_cast<int>(args.Number()));
    } else if (arg == "--png") {
      png = args.Value();
    } else if (arg == "--html") {
      html = args.Value();
    } else if (arg == "--frame") {
      frame = static_cast<int>(args.Number());
    } else if (arg == "--episode") {
      episode = static_cast<int>(args.Number());
    } else if (!arg.empty() && arg[0] != '-' && path.empty()) {
      path = arg;
    } else {
      args.Usage("unexpected argument '" + arg + "'");
    }
  }
  if (path.empty()) args.Usage("no replay file given");
  if (!png.empty() + !html.empty() + (frame >= 0) > 1)
    args.Usage("--png, --html and --frame are one each: give one of them");
  swarm::Replay replay;
  try {
    replay = swarm::ReadReplay(path);
  } catch (const std::runtime_error& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  if ((!png.empty() || frame >= 0) && (episode < 0 || episode >= replay.episodes_size())) {
    spdlog::error("no episode {} (the replay has {})", episode, replay.episodes_size());
    return 2;
  }
  if (!png.empty()) return Draw(replay, episode, png);
  if (!html.empty()) {
    if (!swarm::WriteViewer(replay, html)) return 1;
    spdlog::info("wrote {}: open it in a browser", html);
    return 0;
  }
  if (frame >= 0) return PrintFrame(replay, episode, frame);
  std::printf("episode,step,agent,x,y,z,cluster\n");
  for (const auto& ep : replay.episodes())
    for (const auto& f : ep.frames()) {
      if (f.step() % every != 0) continue;
      for (int a = 0; a * 3 + 2 < f.agents_size(); ++a)
        std::printf("%d,%d,%d,%.3f,%.3f,%.3f,%d\n", ep.episode(), f.step(), a, f.agents(3 * a),
                    f.agents(3 * a + 1), f.agents(3 * a + 2),
                    a < f.cluster_size() ? f.cluster(a) : -1);
    }
  return 0;
}
