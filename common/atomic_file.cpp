#include "common/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/log.h"

namespace swarm {
namespace {

std::string Failed(const std::string& path, const char* what) {
  return path + ": " + what + ": " + std::strerror(errno);
}

// Writes all of `bytes` to `fd`, counting into *written; whether it did (errno says why not).
bool WriteAll(int fd, std::string_view bytes, size_t* written) {
  while (*written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + *written, bytes.size() - *written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    *written += static_cast<size_t>(n);
  }
  return true;
}

}  // namespace

std::string WriteFileAtomically(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Failed(tmp, "cannot create");
  if (size_t written = 0; !WriteAll(fd, bytes, &written)) {
    const std::string why = Failed(tmp, "write failed");
    ::close(fd);
    ::unlink(tmp.c_str());
    return why;
  }
  if (::fsync(fd) != 0) {
    const std::string why = Failed(tmp, "fsync failed");
    ::close(fd);
    ::unlink(tmp.c_str());
    return why;
  }
  if (::close(fd) != 0) return Failed(tmp, "close failed");
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = Failed(path, "rename failed");
    ::unlink(tmp.c_str());
    return why;
  }
  // The rename itself is durable only once the folder is.
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  const std::string dir = parent.empty() ? std::filesystem::path(".").string() : parent.string();
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) return Failed(dir, "cannot open the folder to fsync it");
  // Some filesystems (FUSE, 9p, vboxsf) cannot fsync a folder: the file is in place anyway.
  const bool synced = ::fsync(dfd) == 0 || errno == EINVAL || errno == ENOTSUP;
  const std::string why = synced ? "" : Failed(dir, "fsync of the folder failed");
  ::close(dfd);
  return why;
}

std::string AppendToFile(const std::string& path, std::string_view bytes, size_t* written) {
  *written = 0;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return Failed(path, "cannot open");
  std::string why;
  if (!WriteAll(fd, bytes, written))
    why = Failed(path, "write failed");
  else if (::fdatasync(fd) != 0)
    why = Failed(path, "fdatasync failed");
  ::close(fd);
  return why;
}

bool WriteFileAtomicallyOrLog(const std::string& path, std::string_view bytes) {
  const std::string error = WriteFileAtomically(path, bytes);
  if (!error.empty()) spdlog::error("{}", error);
  return error.empty();
}

std::string ReadRegularFile(const std::string& path, uintmax_t max_bytes, std::string* bytes) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return path + (std::filesystem::exists(path, ec) ? ": not a regular file" : ": no such file");
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return path + ": " + ec.message();
  if (size > max_bytes)
    return path + ": " + std::to_string(size) + " bytes, more than the " +
           std::to_string(max_bytes >> 20) + " MiB such a file may have";
  std::ifstream in(path, std::ios::binary);
  if (!in) return path + ": cannot open the file";
  bytes->resize(size);
  in.read(bytes->data(), static_cast<std::streamsize>(size));
  if (in.gcount() != static_cast<std::streamsize>(size)) return path + ": read failed";
  return "";
}

}  // namespace swarm
