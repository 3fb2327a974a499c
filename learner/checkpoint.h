// Checkpoint files: written atomically (common/atomic_file.h), the last K kept,
// and refused with a clear message when truncated, corrupt or not ours.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "idl/checkpoint.pb.h"

namespace swarm {

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Writes DIR/ckpt-UPDATES.pb (UPDATES zero-padded) and deletes all but the newest `keep`.
// Returns the path. Throws CheckpointError on I/O errors.
std::string WriteCheckpoint(const std::string& dir, const CheckpointState& state, int keep);

// A checkpoint file is at most this big (protobuf's own limit is 2 GiB).
inline constexpr uintmax_t kMaxCheckpointBytes = uintmax_t{2000} << 20;

// Reads and verifies a checkpoint: a regular file within kMaxCheckpointBytes, its format,
// version and checksum, every float finite, its scenario and config there and checked as
// their files would be, its observation size the scenario's. Throws CheckpointError naming the file
// and the problem.
CheckpointState ReadCheckpoint(const std::string& path);
// The same checks on a checkpoint's bytes; `path` names it in messages.
CheckpointState ParseCheckpoint(const std::string& path, const std::string& bytes);

// The newest checkpoint in `dir`, or "" when there is none.
std::string LatestCheckpoint(const std::string& dir);

}  // namespace swarm
