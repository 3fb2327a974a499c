// One way to write a file that a crash never leaves half-written: a temporary file beside it,
// fsync, rename over the target, fsync of the folder. Checkpoints, status files, metrics and
// replays all go through it.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace swarm {

// Replaces `path` with `bytes`. Returns "" on success, else what failed ("PATH: reason").
std::string WriteFileAtomically(const std::string& path, std::string_view bytes);
// Appends `bytes` to `path` (created if missing) and fdatasyncs it: for files that only grow,
// such as metrics.csv. Returns "" on success, else what failed ("PATH: reason"); *written
// counts the bytes that went in either way (a full disk may take part of them).
std::string AppendToFile(const std::string& path, std::string_view bytes, size_t* written);
// The same for the tools' outputs: logs what failed as an error; whether it succeeded.
bool WriteFileAtomicallyOrLog(const std::string& path, std::string_view bytes);

// Files are read back the same careful way: `path` must be a regular file of at most
// `max_bytes` (a device such as /dev/zero or a FIFO would be read for ever). Returns "" and
// fills `bytes`, else what is wrong ("PATH: reason").
std::string ReadRegularFile(const std::string& path, uintmax_t max_bytes, std::string* bytes);

}  // namespace swarm
