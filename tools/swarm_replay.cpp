// swarm_replay: reads a replay written by swarm_sim --replay and prints it as CSV, one row
// per agent per step (episode, step, agent, x, y, z, cluster), for plotting or analysis.
#include <cstdio>
#include <fstream>
#include <string>

#include "idl/replay.pb.h"

namespace {
constexpr const char* kUsage = R"(usage: swarm_replay REPLAY.pb [--every N]

Prints a replay as CSV on standard output: episode,step,agent,x,y,z,cluster.
  --every N   only every N-th step (default 1)
  --help      this text
)";
}

int main(int argc, char** argv) {
  std::string path;
  int every = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (arg == "--every" && i + 1 < argc) {
      every = std::max(1, std::atoi(argv[++i]));
    } else if (!arg.empty() && arg[0] != '-' && path.empty()) {
      path = arg;
    } else {
      std::fprintf(stderr, "swarm_replay: unexpected argument '%s'\n\n%s", arg.c_str(), kUsage);
      return 2;
    }
  }
  if (path.empty()) {
    std::fprintf(stderr, "swarm_replay: no replay file given\n\n%s", kUsage);
    return 2;
  }
  std::ifstream in(path, std::ios::binary);
  swarm::Replay replay;
  if (!in || !replay.ParseFromIstream(&in)) {
    std::fprintf(stderr, "swarm_replay: %s: not a readable replay\n", path.c_str());
    return 1;
  }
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
