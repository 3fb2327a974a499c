#include "tools/replay.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "common/atomic_file.h"
#include "common/checksum.h"
#include "common/log.h"
#include "common/text_proto.h"

namespace swarm {
namespace {

constexpr const char* kReplayFormat = "swarm-replay";
constexpr int kReplayVersion = 1;
constexpr uintmax_t kMaxReplayBytes = uintmax_t{2000} << 20;

}  // namespace

std::string SealReplay(const Replay& replay) {
  ReplayFile file;
  file.set_format(kReplayFormat);
  file.set_version(kReplayVersion);
  replay.SerializeToString(file.mutable_replay());
  file.set_fnv1a64(Fnv1a64(file.replay()));
  return file.SerializeAsString();
}

Replay ReadReplay(const std::string& path) {
  std::string bytes;
  if (const std::string error = ReadRegularFile(path, kMaxReplayBytes, &bytes); !error.empty())
    throw std::runtime_error(error + " (a replay)");
  return ParseReplay(path, bytes);
}

Replay ParseReplay(const std::string& path, const std::string& bytes) {
  ReplayFile file;
  if (!file.ParseFromString(bytes) || file.format() != kReplayFormat)
    throw std::runtime_error(path + ": not a swarm replay (or truncated)");
  if (file.version() != kReplayVersion)
    throw std::runtime_error(path + ": replay version " + std::to_string(file.version()) +
                             " is not supported (this build reads " +
                             std::to_string(kReplayVersion) + ")");
  if (!file.has_fnv1a64() || Fnv1a64(file.replay()) != file.fnv1a64())
    throw std::runtime_error(path + ": replay is truncated or corrupt (checksum mismatch)");
  Replay replay;
  if (!replay.ParseFromString(file.replay()))
    throw std::runtime_error(path + ": the replay does not parse");
  try {
    FieldChecker(nullptr, "replay").AllFinite(replay);
  } catch (const ConfigError& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  return replay;
}

void RecordGeometry(const World& world, ReplayEpisode* episode) {
  for (const auto& o : world.obstacles()) {
    ReplayObstacle* r = episode->add_obstacles();
    r->set_shape(o.geom.shape);
    auto* c = r->mutable_center();
    c->set_x(o.geom.center.x), c->set_y(o.geom.center.y), c->set_z(o.geom.center.z);
    auto* s = r->mutable_size();
    s->set_x(2 * o.geom.half.x), s->set_y(2 * o.geom.half.y), s->set_z(2 * o.geom.half.z);
    r->set_moving(o.moving);
  }
}

void RecordFrame(const World& world, ReplayEpisode* episode, bool edges) {
  ReplayFrame* f = episode->add_frames();
  f->set_step(world.step());
  f->set_surround(static_cast<float>(SurroundFraction(world)));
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
  for (int a = 0; edges && a < world.num_agents(); ++a)
    for (int b = a + 1; b < world.num_agents(); ++b)
      if (Distance(pos[a], pos[b]) <= dc) f->add_edges(a), f->add_edges(b);
  for (int c : world.agent_cluster()) f->add_cluster(c);
  for (int j = 0; j < world.num_targets(); ++j)
    if (!world.target_active()[j]) f->add_inactive_targets(j);
  const auto obstacles = world.obstacles();
  for (size_t i = 0; i < obstacles.size(); ++i)
    if (!obstacles[i].active) f->add_inactive_obstacles(static_cast<int>(i));
}

PlotFolder::PlotFolder(const std::string& prefix) {
  static std::atomic<int> count{0};
  path_ = std::filesystem::temp_directory_path() /
          (prefix + "_" + std::to_string(::getpid()) + "_" + std::to_string(count++));
  std::filesystem::create_directories(path_);
}

PlotFolder::~PlotFolder() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

void WritePaths(const Replay& replay, const ReplayEpisode& ep, const std::filesystem::path& dir) {
  // Paths: one gnuplot data block per agent and per target (blocks separated by two blank
  // lines).
  std::ofstream agents(dir / "agents.dat"), targets(dir / "targets.dat");
  const int n = ep.frames_size() > 0 ? ep.frames(0).agents_size() / 3 : 0;
  const int t = ep.frames_size() > 0 ? ep.frames(0).targets_size() / 3 : 0;
  // A step longer than an agent can fly (three times max_speed x time_step) is a respawn,
  // or a target relocated by its random tick: the path breaks there (one blank line)
  // instead of drawing a line across the arena.
  const Scenario& sc = replay.scenario();
  const float jump = 3 * sc.agents().max_speed() * sc.physics().time_step();
  auto path = [&](std::ofstream& out, int i, bool agent) {
    const float* prev = nullptr;
    for (const ReplayFrame& f : ep.frames()) {
      // An untracked target is not drawn: its path breaks while it is out.
      if (!agent && std::find(f.inactive_targets().begin(), f.inactive_targets().end(), i) !=
                        f.inactive_targets().end()) {
        if (prev != nullptr) out << "\n";
        prev = nullptr;
        continue;
      }
      const float* p = (agent ? f.agents().data() : f.targets().data()) + 3 * i;
      if (prev != nullptr) {
        const float dx = p[0] - prev[0], dy = p[1] - prev[1], dz = p[2] - prev[2];
        if (dx * dx + dy * dy + dz * dz > jump * jump) out << "\n";
      }
      out << p[0] << " " << p[1] << " " << p[2];
      if (agent) out << " " << i;
      out << "\n";
      prev = p;
    }
    out << "\n\n";
  };
  for (int a = 0; a < n; ++a) path(agents, a, true);
  for (int j = 0; j < t; ++j) path(targets, j, false);
}

void PlotPaths(std::ostream& gp, const Replay& replay, const ReplayEpisode& ep, View view,
               const std::filesystem::path& dir, const std::string& title) {
  const bool top = view == View::kTop;
  gp << "unset object\nset key off\nset size ratio -1\nunset colorbox\nset palette rgb 33,13,10\n";
  // Obstacles that events add or remove are drawn lighter, in blue.
  std::vector<char> sometimes_out(ep.obstacles_size(), 0);
  for (const ReplayFrame& f : ep.frames())
    for (int i : f.inactive_obstacles())
      if (i >= 0 && i < ep.obstacles_size()) sometimes_out[i] = 1;
  int id = 1;
  for (int i = 0; i < ep.obstacles_size(); ++i) {
    const ReplayObstacle& o = ep.obstacles(i);
    const float cu = o.center().x(), cv = top ? o.center().y() : o.center().z();
    const float su = o.size().x(), sv = top ? o.size().y() : o.size().z();
    const char* style = sometimes_out[i] ? "fc rgb '#a0b8e0'"
                        : o.moving()     ? "fc rgb '#e0a0a0'"
                                         : "fc rgb '#b0b0b0'";
    if (o.shape() == SPHERE || (o.shape() == CYLINDER && top))
      gp << "set object " << id++ << " circle at " << cu << "," << cv << " size " << su / 2
         << " fs solid 0.6 noborder " << style << " behind\n";
    else
      gp << "set object " << id++ << " rect center " << cu << "," << cv << " size " << su << ","
         << sv << " fs solid 0.6 noborder " << style << " behind\n";
  }
  const float arena = replay.scenario().arena_size();
  const int v = top ? 2 : 3;
  gp << "set title '" << title << "'\nset xlabel 'x'\nset ylabel '" << (top ? "y" : "z")
     << "'\nset xrange [0:" << arena << "]\nset yrange [0:" << arena << "]\n"
     << "plot '" << (dir / "agents.dat").string() << "' u 1:" << v << ":4 w l lw 1 lc palette, '"
     << (dir / "targets.dat").string() << "' u 1:" << v
     << " w lp lw 3 pt 7 ps 1.5 pi 60 lc rgb 'black'\nunset object\n";
}

bool RunGnuplot(const std::filesystem::path& script) {
  const std::string cmd = "gnuplot '" + script.string() + "'";
  if (std::system(cmd.c_str()) == 0) return true;
  spdlog::error("gnuplot failed on {} (is gnuplot-nox installed?)", script.string());
  return false;
}

}  // namespace swarm
