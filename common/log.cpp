#include "common/log.h"

#include <spdlog/sinks/stdout_sinks.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <utility>

namespace swarm::log {

std::optional<spdlog::level::level_enum> ParseLevel(std::string_view name) {
  static constexpr std::array<std::pair<std::string_view, spdlog::level::level_enum>, 6> kNames{
      {{"trace", spdlog::level::trace},
       {"debug", spdlog::level::debug},
       {"info", spdlog::level::info},
       {"warn", spdlog::level::warn},
       {"error", spdlog::level::err},
       {"off", spdlog::level::off}}};
  for (const auto& [n, level] : kNames)
    if (n == name) return level;
  return std::nullopt;
}

std::string Pattern(std::string_view role, uint64_t incarnation) {
  std::string who(role);
  if (incarnation != 0) {
    char id[20];
    std::snprintf(id, sizeof id, " %016llx", static_cast<unsigned long long>(incarnation));
    who += id;
  }
  // spdlog reads '%' as a flag: a role never holds one, but keep it literal anyway.
  std::string escaped;
  for (char c : who) escaped += c == '%' ? std::string("%%") : std::string(1, c);
  return "[%Y-%m-%d %H:%M:%S.%e] [" + escaped + "] [%l] %v";
}

void Init(std::string_view role, uint64_t incarnation, spdlog::level::level_enum level) {
  auto logger = std::make_shared<spdlog::logger>(std::string(role),
                                                 std::make_shared<spdlog::sinks::stderr_sink_mt>());
  logger->set_pattern(Pattern(role, incarnation));
  logger->set_level(level);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(std::move(logger));
}

void Fatal(std::string_view message) {
  spdlog::critical("{}", message);
  spdlog::default_logger()->flush();
  std::abort();
}

namespace {
// Libraries, tests and benchmarks log before (or without) a main's Init: to stderr, with our
// pattern, never to spdlog's default stdout logger.
const bool kStderrByDefault = (Init("swarm"), true);
}  // namespace

bool RateLimited::Due(int64_t* repeats) {
  const auto now = std::chrono::steady_clock::now();
  if (logged_ && now - last_ < interval_) {
    ++suppressed_;
    return false;
  }
  *repeats = suppressed_;
  suppressed_ = 0;
  logged_ = true;
  last_ = now;
  return true;
}

}  // namespace swarm::log
