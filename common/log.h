// Logging for every binary and library: spdlog with one pattern that names the process's role
// and incarnation, levels set by --log-level, and rate-limited warnings for what repeats.
#pragma once

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace swarm::log {

// The names --log-level takes: trace, debug, info, warn, error, off.
inline constexpr const char* kLevels = "trace, debug, info, warn, error, off";
std::optional<spdlog::level::level_enum> ParseLevel(std::string_view name);

// Makes the default logger write to stderr as "[time] [role id] [level] message", where id
// is the incarnation in hex (omitted when 0), at `level`. Until a main calls it, the default
// logger is Init("swarm") (stderr, info), not spdlog's own (stdout).
void Init(std::string_view role, uint64_t incarnation = 0,
          spdlog::level::level_enum level = spdlog::level::info);

// Logs `message` as critical and aborts: a programming error, stopped in every build type.
[[noreturn]] void Fatal(std::string_view message);

// The pattern Init sets, for sinks added later (tests).
std::string Pattern(std::string_view role, uint64_t incarnation);

// A warning that repeats (a rejected fragment, a failed status write): the first one is
// logged at once, later ones at most once per `interval`, each with the count since the last.
class RateLimited {
 public:
  RateLimited() = default;
  explicit RateLimited(std::chrono::milliseconds interval) : interval_(interval) {}
  // Counts one occurrence; true when it is to be logged now, with `*repeats` the occurrences
  // not logged since the last time (0 the first time).
  bool Due(int64_t* repeats);

 private:
  std::chrono::milliseconds interval_{std::chrono::seconds(10)};
  std::chrono::steady_clock::time_point last_{};
  bool logged_ = false;
  int64_t suppressed_ = 0;
};

}  // namespace swarm::log
