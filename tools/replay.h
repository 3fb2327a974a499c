// Replays (idl/replay.proto): a World recorded step by step into a ReplayEpisode, and an
// episode's paths drawn with gnuplot (swarm_replay's pictures, swarm_eval's top views).
#pragma once

#include <filesystem>
#include <ostream>
#include <string>

#include "idl/replay.pb.h"
#include "world/world.h"

namespace swarm {

// A replay as its file holds it: a ReplayFile around `replay`, with its checksum.
std::string SealReplay(const Replay& replay);
// Reads a replay file: a regular file within 2000 MiB, format, version and checksum, every
// float finite. Throws std::runtime_error naming the file and the problem.
Replay ReadReplay(const std::string& path);
// The same checks on a replay file's bytes; `path` names it in messages.
Replay ParseReplay(const std::string& path, const std::string& bytes);

// The world's obstacles into `episode`: once, before its first frame.
void RecordGeometry(const World& world, ReplayEpisode* episode);
// The world as it is now, as the episode's next frame; the communication graph's edges
// too unless `edges` is false (they cost O(agents^2) and a picture of paths needs none).
void RecordFrame(const World& world, ReplayEpisode* episode, bool edges = true);

// A folder of its own under the system's temporary folder for gnuplot's data and script,
// removed with everything in it when this goes.
class PlotFolder {
 public:
  explicit PlotFolder(const std::string& prefix);
  ~PlotFolder();
  PlotFolder(const PlotFolder&) = delete;
  PlotFolder& operator=(const PlotFolder&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Writes the paths of `episode` into DIR/agents.dat (one gnuplot data block per agent: x y z
// agent) and DIR/targets.dat (one block per target: x y z), each broken with a blank line
// where it jumps (an agent respawned, a target relocated by its random tick).
void WritePaths(const Replay& replay, const ReplayEpisode& episode,
                const std::filesystem::path& dir);

// Which plane a picture of the arena shows.
enum class View { kTop, kSide };  // x-y, x-z

// Appends the gnuplot commands of one plot: the static obstacles (grey; moving ones pink, at
// their first place), the agents' paths (coloured by agent) and the targets' (black) that
// WritePaths put in `dir`, seen from `view`, titled `title`.
void PlotPaths(std::ostream& gp, const Replay& replay, const ReplayEpisode& episode, View view,
               const std::filesystem::path& dir, const std::string& title);

// Runs gnuplot on `script`; false (with an error logged) when it fails.
bool RunGnuplot(const std::filesystem::path& script);

}  // namespace swarm
