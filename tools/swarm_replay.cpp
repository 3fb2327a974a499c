// swarm_replay: reads a replay written by swarm_sim --replay and prints it as CSV, one row
// per agent per step (episode, step, agent, x, y, z, cluster), or draws one episode as a
// picture (top and side views of the trajectories, and the communication-graph components
// over time) with gnuplot.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>
#include <vector>

#include "common/cli.h"
#include "idl/replay.pb.h"

namespace {
constexpr const char* kUsage =
    R"(usage: swarm_replay REPLAY.pb [--every N] [--png OUT.png [--episode E]]

Prints a replay as CSV on standard output: episode,step,agent,x,y,z,cluster.
  --every N     only every N-th step (default 1)
  --png OUT     instead, draw episode E (default 0) into OUT.png with gnuplot: top view
                (x-y) and side view (x-z) of the agents' (coloured) and targets' (black)
                paths over the static obstacles (grey; a path breaks where its agent
                respawns), and the number of communication-graph components per step
  --episode E   the episode to draw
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

// Writes the episode's paths (agents.dat, targets.dat) and components per step (comp.dat)
// into `dir`, as gnuplot data.
void WriteData(const swarm::Replay& replay, const swarm::ReplayEpisode& ep,
               const std::filesystem::path& dir) {
  // Paths: one gnuplot data block per agent and per target (blocks separated by two blank
  // lines).
  std::ofstream agents(dir / "agents.dat"), targets(dir / "targets.dat"), comps(dir / "comp.dat");
  const int n = ep.frames_size() > 0 ? ep.frames(0).agents_size() / 3 : 0;
  const int t = ep.frames_size() > 0 ? ep.frames(0).targets_size() / 3 : 0;
  // A step longer than an agent can fly (three times max_speed x time_step) is a respawn:
  // the path breaks there (one blank line) instead of drawing a line across the arena.
  const swarm::Scenario& sc = replay.scenario();
  const float jump = 3 * sc.agents().max_speed() * sc.physics().time_step();
  for (int a = 0; a < n; ++a) {
    for (int i = 0; i < ep.frames_size(); ++i) {
      const auto& f = ep.frames(i);
      if (i > 0) {
        const auto& prev = ep.frames(i - 1);
        float d2 = 0;
        for (int k = 0; k < 3; ++k) {
          const float d = f.agents(3 * a + k) - prev.agents(3 * a + k);
          d2 += d * d;
        }
        if (d2 > jump * jump) agents << "\n";
      }
      agents << f.agents(3 * a) << " " << f.agents(3 * a + 1) << " " << f.agents(3 * a + 2) << " "
             << a << "\n";
    }
    agents << "\n\n";
  }
  for (int j = 0; j < t; ++j) {
    for (const auto& f : ep.frames())
      targets << f.targets(3 * j) << " " << f.targets(3 * j + 1) << " " << f.targets(3 * j + 2)
              << "\n";
    targets << "\n\n";
  }
  for (const auto& f : ep.frames()) comps << f.step() << " " << Components(f) << "\n";
}

// The gnuplot script that draws `dir`'s data into `png`.
void WritePlot(const swarm::Replay& replay, int episode, const std::filesystem::path& dir,
               const std::string& png) {
  const swarm::ReplayEpisode& ep = replay.episodes(episode);
  const int n = ep.frames_size() > 0 ? ep.frames(0).agents_size() / 3 : 0;
  const int t = ep.frames_size() > 0 ? ep.frames(0).targets_size() / 3 : 0;
  const float arena = replay.scenario().arena_size();
  std::ofstream gp(dir / "plot.gp");
  gp << "set terminal pngcairo size 1800,620 font ',11' noenhanced\nset output '" << png << "'\n"
     << "set multiplot layout 1,3 title '" << replay.scenario().name() << ", episode " << episode
     << ": " << n << " agents, " << t << " targets'\n"
     << "set key off\nset size ratio -1\nunset colorbox\nset palette rgb 33,13,10\n";
  auto objects = [&](int u, int v) {
    int id = 1;
    for (const auto& o : ep.obstacles()) {
      const float cu = u == 0 ? o.center().x() : o.center().y();
      const float cv = v == 1 ? o.center().y() : o.center().z();
      const float su = u == 0 ? o.size().x() : o.size().y();
      const float sv = v == 1 ? o.size().y() : o.size().z();
      const char* style = o.moving() ? "fc rgb '#e0a0a0'" : "fc rgb '#b0b0b0'";
      if (o.shape() == swarm::SPHERE || (o.shape() == swarm::CYLINDER && v == 1))
        gp << "set object " << id++ << " circle at " << cu << "," << cv << " size " << su / 2
           << " fs solid 0.6 noborder " << style << " behind\n";
      else
        gp << "set object " << id++ << " rect center " << cu << "," << cv << " size " << su << ","
           << sv << " fs solid 0.6 noborder " << style << " behind\n";
    }
  };
  const char* views[2][3] = {{"top view", "x", "y"}, {"side view", "x", "z"}};
  for (int view = 0; view < 2; ++view) {
    gp << "unset object\n";
    objects(0, view == 0 ? 1 : 2);
    gp << "set title '" << views[view][0] << "'\nset xlabel '" << views[view][1]
       << "'\nset ylabel '" << views[view][2] << "'\nset xrange [0:" << arena
       << "]\nset yrange [0:" << arena << "]\n"
       << "plot '" << (dir / "agents.dat").string() << "' u 1:" << (view == 0 ? 2 : 3)
       << ":4 w l lw 1 lc palette, '" << (dir / "targets.dat").string()
       << "' u 1:" << (view == 0 ? 2 : 3) << " w lp lw 3 pt 7 ps 1.5 pi 60 lc rgb 'black'\n";
  }
  gp << "unset object\nset size noratio\nset title 'communication graph'\nset xlabel 'step'\n"
     << "set ylabel 'components'\nset autoscale\nset yrange [0:*]\nplot '"
     << (dir / "comp.dat").string() << "' w l lw 2 lc rgb '#206020'\nunset multiplot\n";
}

int Draw(const swarm::Replay& replay, int episode, const std::string& png) {
  if (episode < 0 || episode >= replay.episodes_size()) {
    spdlog::error("no episode {} (the replay has {})", episode, replay.episodes_size());
    return 2;
  }
  const auto dir =
      std::filesystem::temp_directory_path() / ("swarm_replay_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  WriteData(replay, replay.episodes(episode), dir);
  WritePlot(replay, episode, dir, png);
  const std::string cmd = "gnuplot '" + (dir / "plot.gp").string() + "'";
  const int rc = std::system(cmd.c_str());
  std::filesystem::remove_all(dir);
  if (rc != 0) {
    spdlog::error("gnuplot failed (is gnuplot-nox installed?)");
    return 1;
  }
  spdlog::info("wrote {}", png);
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  std::string path, png;
  int every = 1, episode = 0;
  swarm::Args args(argc, argv, "swarm_replay", kUsage);
  while (args.Next()) {
    const std::string& arg = args.arg();
    if (arg == "--every") {
      every = std::max(1, static_cast<int>(args.Number()));
    } else if (arg == "--png") {
      png = args.Value();
    } else if (arg == "--episode") {
      episode = static_cast<int>(args.Number());
    } else if (!arg.empty() && arg[0] != '-' && path.empty()) {
      path = arg;
    } else {
      args.Usage("unexpected argument '" + arg + "'");
    }
  }
  if (path.empty()) args.Usage("no replay file given");
  std::ifstream in(path, std::ios::binary);
  swarm::Replay replay;
  if (!in || !replay.ParseFromIstream(&in)) {
    spdlog::error("{}: not a readable replay", path);
    return 1;
  }
  if (!png.empty()) return Draw(replay, episode, png);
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
