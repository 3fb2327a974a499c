// Loading and checking training configs (idl/train_config.proto).
#pragma once

#include <string>

#include "common/text_proto.h"
#include "idl/train_config.pb.h"

namespace swarm {

// Reads and validates a config; throws ConfigError "FILE:LINE: FIELD: REASON".
TrainConfig LoadTrainConfig(const std::string& path);

// Checks ranges. `file` (may be null) supplies line numbers for messages.
void ValidateTrainConfig(const TrainConfig& config, const TextProtoFile* file);

}  // namespace swarm
