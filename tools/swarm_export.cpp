// swarm_export: a learner checkpoint's deterministic policy as an ONNX model, for running it
// outside swarm (docs/export.md).
#include <exception>
#include <string>

#include "common/atomic_file.h"
#include "common/cli.h"
#include "tools/controller.h"
#include "tools/onnx_export.h"

namespace {

constexpr const char* kUsage = R"(usage: swarm_export CHECKPOINT --onnx OUT.onnx [options]

Writes the deterministic policy of a learner checkpoint (RUN_DIR/ckpt-*.pb) as an ONNX model
(opset 17): the observation normaliser, the mean network and, for SAC, the tanh of the mean.
Input "obs" (batch x obs_size raw observations), output "action" (batch x 3); recurrent
policies also take "h_in", "c_in" and give "h_out", "c_out" (batch x memory_size, zeros at
an episode's start). metadata_props hold the observation layout, sizes, algorithm and the
checkpoint's path and counters (docs/export.md).

  --onnx OUT.onnx   where to write the model (written atomically)
  --log-level LEVEL trace, debug, info (default), warn, error or off
  --help            this text
)";

}  // namespace

int main(int argc, char** argv) {
  swarm::Args args(argc, argv, "swarm_export", kUsage);
  std::string checkpoint, onnx;
  while (args.Next()) {
    if (args.arg() == "--onnx")
      onnx = args.Value();
    else if (!args.arg().empty() && args.arg()[0] != '-' && checkpoint.empty())
      checkpoint = args.arg();
    else
      args.Usage("unknown option " + args.arg());
  }
  if (checkpoint.empty()) args.Usage("a CHECKPOINT is required");
  if (onnx.empty()) args.Usage("--onnx OUT.onnx is required");
  std::string bytes;
  int nodes = 0;
  try {
    const swarm::CheckpointPolicy policy = swarm::ReadCheckpointPolicy(checkpoint);
    const onnx::ModelProto model = swarm::ExportOnnx(policy);
    nodes = model.graph().node_size();
    if (!model.SerializeToString(&bytes))
      throw std::runtime_error(onnx + ": the model does not serialise");
  } catch (const std::exception& e) {  // CheckpointError, a network that does not fit
    spdlog::error("{}", e.what());
    return 1;
  }
  if (!swarm::WriteFileAtomicallyOrLog(onnx, bytes)) return 1;
  spdlog::info("{}: {} nodes, {} bytes, from {}", onnx, nodes, bytes.size(), checkpoint);
  return 0;
}
