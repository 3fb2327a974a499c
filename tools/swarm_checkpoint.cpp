// swarm_checkpoint: what a checkpoint holds. Prints its run, counters and sizes, or with
// --weights writes its flattened parameters as raw little-endian floats to standard output
// (for `sha256sum`: two runs gave the same policy when the hashes match).
#include <unistd.h>

#include <cstdio>
#include <string>

#include "common/cli.h"
#include "learner/checkpoint.h"

namespace {

constexpr const char* kUsage =
    R"(usage: swarm_checkpoint [--weights] FILE

Reads a learner checkpoint (RUN_DIR/ckpt-*.pb), verifies its checksum and prints its run id,
agent-steps, updates, policy version, episodes and the sizes it holds.

  --weights         write the flattened weights as raw floats to standard output instead
  --log-level LEVEL trace, debug, info (default), warn, error or off
  --help            this text
)";

}  // namespace

int main(int argc, char** argv) {
  swarm::Args args(argc, argv, "swarm_checkpoint", kUsage);
  std::string path;
  bool weights = false;
  while (args.Next()) {
    if (args.arg() == "--weights")
      weights = true;
    else if (!args.arg().empty() && args.arg()[0] != '-' && path.empty())
      path = args.arg();
    else
      args.Usage("unknown option " + args.arg());
  }
  if (path.empty()) args.Usage("a checkpoint FILE is required");
  swarm::CheckpointState st;
  try {
    st = swarm::ReadCheckpoint(path);
  } catch (const swarm::CheckpointError& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  if (weights) {
    if (isatty(1)) args.Usage("--weights writes binary: redirect or pipe standard output");
    const size_t n = static_cast<size_t>(st.weights_size());
    return std::fwrite(st.weights().data(), sizeof(float), n, stdout) == n ? 0 : 1;
  }
  std::printf(
      "run %s\nsteps %lld\nupdates %lld\nversion %lld\nepisodes %lld\nobs_size %d\n"
      "act_size %d\nweights %d\noptimizer %d\nreplay_buffer_bytes %zu\nwall_seconds %.1f\n",
      st.run_id().c_str(), static_cast<long long>(st.steps()), static_cast<long long>(st.updates()),
      static_cast<long long>(st.policy_version()), static_cast<long long>(st.episodes()),
      st.obs_size(), st.act_size(), st.weights_size(), st.optimizer_size(),
      st.replay_buffer().size(), st.wall_seconds());
  return 0;
}
