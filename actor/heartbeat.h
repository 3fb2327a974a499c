// An actor's heartbeat, on a thread of its own: every second its status goes to the learner
// (ActorChannel::Heartbeat) and, when asked, to a JSON file for health checks; every 10 s a
// progress line.
#pragma once

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include "actor/actor.h"
#include "common/log.h"

namespace swarm {

class Heartbeat {
 public:
  // `status_path` empty: no file.
  Heartbeat(const Actor& actor, ActorChannel* channel, std::string status_path);
  ~Heartbeat();
  Heartbeat(const Heartbeat&) = delete;
  Heartbeat& operator=(const Heartbeat&) = delete;

 private:
  void Beat(std::chrono::steady_clock::time_point now);

  const Actor& actor_;
  ActorChannel* channel_;
  const std::string status_path_;
  const std::chrono::steady_clock::time_point started_;
  std::chrono::steady_clock::time_point last_;
  int64_t last_steps_ = 0;
  int tick_ = 0;
  log::RateLimited write_failures_{std::chrono::minutes(1)},
      send_failures_{std::chrono::minutes(1)};
  std::atomic<bool> done_{false};
  std::thread thread_;
};

}  // namespace swarm
