// ONNX export of a checkpoint's deterministic policy (swarm_export --onnx, docs/export.md):
// the observation normaliser, the mean network (feed-forward, or trunk -> one LSTM step ->
// linear head with the LSTM state as inputs and outputs) and, for SAC, the tanh that squashes
// the mean. Written with ONNX's own schema (libonnx-dev's onnx.proto, compiled in idl/).
#pragma once

#include <cstdint>
#include <string>

#include "idl/onnx.pb.h"
#include "idl/scenario.pb.h"
#include "tools/controller.h"

namespace swarm {

// Opset 17 and IR version 8: what ONNX 1.12 (Debian 12's python3-onnx) checks.
inline constexpr int64_t kOnnxOpset = 17, kOnnxIrVersion = 8;

// The graph's inputs and outputs; the batch dimension is the symbol "batch". obs: raw
// observations (batch x obs_size); action: batch x act_size. Recurrent policies also take
// h_in, c_in and give h_out, c_out (batch x memory_size, zeros at an episode's start).
inline constexpr const char* kOnnxObs = "obs";
inline constexpr const char* kOnnxAction = "action";
inline constexpr const char* kOnnxHIn = "h_in";
inline constexpr const char* kOnnxCIn = "c_in";
inline constexpr const char* kOnnxHOut = "h_out";
inline constexpr const char* kOnnxCOut = "c_out";

// The deterministic action of `policy` (GaussianPolicy::Act with deterministic = true) as an
// ONNX model, metadata_props included. Throws std::runtime_error naming the checkpoint when
// its weights do not fit its network.
onnx::ModelProto ExportOnnx(const CheckpointPolicy& policy);

// `scenario`'s observation layout as the metadata holds it (key "observation_layout"): a JSON
// array with one {"name", "offset", "width", "count", "unit"} per block, in observation order.
std::string ObservationLayoutJson(const Scenario& scenario);

}  // namespace swarm
