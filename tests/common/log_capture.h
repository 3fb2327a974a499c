// A test sink on the default logger: what a test expects to be logged (a rejected fragment, an
// actor gone) is asserted on, not just printed.
#pragma once

#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace swarm::testing {

class LogCapture {
 public:
  LogCapture() : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(4096)) {
    sink_->set_pattern("%l %v");
    spdlog::default_logger()->sinks().push_back(sink_);
  }
  ~LogCapture() {
    auto& sinks = spdlog::default_logger()->sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
  }
  LogCapture(const LogCapture&) = delete;
  LogCapture& operator=(const LogCapture&) = delete;

  // Messages logged at `level` since construction, without the pattern.
  std::vector<std::string> Messages(spdlog::level::level_enum level) const {
    std::vector<std::string> out;
    for (const auto& m : sink_->last_raw())
      if (m.level == level) out.emplace_back(m.payload.data(), m.payload.size());
    return out;
  }
  // How many messages at `level` contain `text`.
  int Count(spdlog::level::level_enum level, std::string_view text) const {
    int n = 0;
    for (const std::string& m : Messages(level)) n += m.find(text) != std::string::npos;
    return n;
  }

 private:
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
};

}  // namespace swarm::testing
