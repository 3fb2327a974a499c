// One way to write a file that a crash never leaves half-written: a temporary file beside it,
// fsync, rename over the target, fsync of the folder. Checkpoints, status files, metrics and
// replays all go through it.
#pragma once

#include <string>
#include <string_view>

namespace swarm {

// Replaces `path` with `bytes`. Returns "" on success, else what failed ("PATH: reason").
std::string WriteFileAtomically(const std::string& path, std::string_view bytes);
// The same for the tools' outputs: logs what failed as an error; whether it succeeded.
bool WriteFileAtomicallyOrLog(const std::string& path, std::string_view bytes);

}  // namespace swarm
