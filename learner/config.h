// Loading and checking training configs (idl/train_config.proto).
#pragma once

#include <string>
#include <vector>

#include "common/text_proto.h"
#include "idl/train_config.pb.h"

namespace swarm {

// Reads a config, merges each of `sets` (config fields in protobuf text format, as
// swarm_learner --set takes them) into it in order, and validates the result; throws
// ConfigError "FILE:LINE: FIELD: REASON", or "FILE with --set 'TEXT': FIELD: REASON" for a
// value a --set brought. A --set's field replaces the file's; a list (network.hidden) given
// in a --set replaces the file's list.
TrainConfig LoadTrainConfig(const std::string& path, const std::vector<std::string>& sets = {});

// network.hidden holds at most this many layers (each 1-4096 wide).
inline constexpr int kMaxHiddenLayers = 8;

// Checks ranges. `file` (may be null) supplies line numbers for messages.
void ValidateTrainConfig(const TrainConfig& config, const TextProtoFile* file);

}  // namespace swarm
