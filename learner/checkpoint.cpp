#include "learner/checkpoint.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "common/atomic_file.h"
#include "common/text_proto.h"
#include "learner/config.h"
#include "world/scenario.h"

namespace swarm {
namespace {

constexpr const char* kFormat = "swarm-checkpoint";
constexpr int kVersion = 1;

uint64_t Fnv1a64(const std::string& bytes) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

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
  // A regular file of bounded size: /dev/zero or a FIFO would be read for ever.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    if (!std::filesystem::exists(path, ec))
      throw CheckpointError(path + ": cannot open the checkpoint (no such file)");
    throw CheckpointError(path + ": not a regular file");
  }
  const auto size = std::filesystem::file_size(path, ec);
  if (ec || size > kMaxCheckpointBytes)
    throw CheckpointError(path + ": " + (ec ? ec.message() : std::to_string(size) + " bytes") +
                          ": checkpoints are at most " + std::to_string(kMaxCheckpointBytes >> 20) +
                          " MiB");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError(path + ": cannot open the checkpoint");
  std::stringstream ss;
  ss << in.rdbuf();
  CheckpointFile file;
  if (!file.ParseFromString(ss.str()) || !file.has_format())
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
    FieldChecker(nullptr, "checkpoint").AllFinite(state);  // weights, optimiser, statistics
    if (state.has_scenario()) {
      ValidateScenario(state.scenario(), nullptr);
      if (state.obs_size() != ObservationSize(state.scenario()))
        throw ConfigError("obs_size " + std::to_string(state.obs_size()) +
                          " is not its scenario's (" +
                          std::to_string(ObservationSize(state.scenario())) + ")");
    }
    if (state.has_config()) ValidateTrainConfig(state.config(), nullptr);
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
