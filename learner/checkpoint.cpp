#include "learner/checkpoint.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "common/atomic_file.h"
#include "common/checksum.h"
#include "common/policy.h"
#include "common/text_proto.h"
#include "learner/config.h"
#include "world/scenario.h"

namespace swarm {
namespace {

constexpr const char* kFormat = "swarm-checkpoint";
constexpr int kVersion = 1;

std::vector<std::filesystem::path> Checkpoints(const std::string& dir) {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("ckpt-", 0) == 0 && e.path().extension() == ".pb") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());  // zero-padded numbers sort in order
  return out;
}

}  // namespace

std::string WriteCheckpoint(const std::string& dir, const CheckpointState& state, int keep) {
  CheckpointFile file;
  file.set_format(kFormat);
  file.set_version(kVersion);
  state.SerializeToString(file.mutable_state());
  file.set_fnv1a64(Fnv1a64(file.state()));
  const std::string bytes = file.SerializeAsString();
  char name[64];
  std::snprintf(name, sizeof(name), "ckpt-%09lld.pb", static_cast<long long>(state.updates()));
  const std::string path = (std::filesystem::path(dir) / name).string();
  const std::string error = WriteFileAtomically(path, bytes);
  if (!error.empty()) throw CheckpointError(error);
  auto all = Checkpoints(dir);
  for (size_t i = 0; i + keep < all.size(); ++i) std::filesystem::remove(all[i]);
  return path;
}

CheckpointState ReadCheckpoint(const std::string& path) {
  std::string bytes;
  if (const std::string error = ReadRegularFile(path, kMaxCheckpointBytes, &bytes); !error.empty())
    throw CheckpointError(error + " (a checkpoint)");
  return ParseCheckpoint(path, bytes);
}

CheckpointState ParseCheckpoint(const std::string& path, const std::string& bytes) {
  CheckpointFile file;
  if (!file.ParseFromString(bytes) || !file.has_format())
    throw CheckpointError(path + ": not a swarm checkpoint (or truncated)");
  if (file.format() != kFormat)
    throw CheckpointError(path + ": not a swarm checkpoint (format '" + file.format() + "')");
  if (file.version() != kVersion)
    throw CheckpointError(path + ": checkpoint version " + std::to_string(file.version()) +
                          " is not supported (this build reads " + std::to_string(kVersion) + ")");
  if (!file.has_fnv1a64() || Fnv1a64(file.state()) != file.fnv1a64())
    throw CheckpointError(path + ": checkpoint is truncated or corrupt (checksum mismatch)");
  CheckpointState state;
  if (!state.ParseFromString(file.state()))
    throw CheckpointError(path + ": checkpoint state does not parse");
  // What is inside is checked as files are: an edited checkpoint with a valid checksum must
  // reach neither the world nor the learner.
  try {
    const FieldChecker k(nullptr, "checkpoint");
    k.AllFinite(state);                             // weights, optimiser, statistics
    for (int i = 0; i < state.weights_size(); ++i)  // 1e30 livelocked a resumed learner
      if (std::abs(state.weights(i)) > kMaxAbsWeight)
        k.Fail("weights[" + std::to_string(i) + "]",
               "beyond +-" + FieldChecker::Str(kMaxAbsWeight) + " (got " +
                   FieldChecker::Str(state.weights(i)) + ")");
    if (!state.has_scenario() || !state.has_config())
      throw ConfigError("no scenario or no config: not a learner's checkpoint");
    ValidateScenario(state.scenario(), nullptr);
    if (state.obs_size() != ObservationSize(state.scenario()))
      throw ConfigError("obs_size " + std::to_string(state.obs_size()) +
                        " is not its scenario's (" +
                        std::to_string(ObservationSize(state.scenario())) + ")");
    k.InRange("act_size", state.act_size(), 1, 64);
    ValidateTrainConfig(state.config(), nullptr);
  } catch (const ConfigError& e) {
    throw CheckpointError(path + ": " + e.what());
  }
  return state;
}

std::string LatestCheckpoint(const std::string& dir) {
  const auto all = Checkpoints(dir);
  return all.empty() ? "" : all.back().string();
}

}  // namespace swarm
