// The two ends of the link between actors and the learner. Each has an in-process
// implementation (InProcessChannel, common/in_process_channel.h: actor threads of the learner's
// process) and a DDS one (common/dds/channel.h: separate processes).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/messages.h"

namespace swarm {

// WaitPolicy's timeout for no time limit.
inline constexpr std::chrono::milliseconds kWaitForever = std::chrono::milliseconds::max();

// What an actor sends and receives.
class ActorChannel {
 public:
  virtual ~ActorChannel() = default;
  // Waits for the run to join: false when `stop` is set or the channel is closed first.
  virtual bool WaitRunSpec(RunSpec* spec, const std::atomic<bool>& stop) = 0;
  // Sends a fragment. Blocks while the learner's queue is full (backpressure) or no learner
  // is there; false once closed.
  virtual bool Publish(Fragment fragment) = 0;
  // The newest policy (null before the first).
  virtual std::shared_ptr<const PolicySnapshot> LatestPolicy() = 0;
  // Waits until a policy with version >= `version` is published (over DDS, also any weights
  // of a restarted learner), or `timeout` has passed; then the newest policy, after a timeout
  // perhaps older than `version` (or null, if there is none yet). Null once closed.
  virtual std::shared_ptr<const PolicySnapshot> WaitPolicy(int64_t version,
                                                           std::chrono::milliseconds timeout) = 0;
  std::shared_ptr<const PolicySnapshot> WaitPolicy(int64_t version) {
    return WaitPolicy(version, kWaitForever);
  }
  // Tells the learner this actor is alive, and how it does.
  virtual void Heartbeat(const ActorStatus& status) = 0;
  // Whether a learner is there to take fragments now.
  virtual bool LearnerPresent() = 0;
  // Weights and RunSpecs this end refused to act on, by reason (over DDS: DdsActorChannel);
  // in one process, where the learner is trusted, none.
  virtual std::map<std::string, int64_t> Refused() { return {}; }
  // Wakes every wait; later calls fail.
  virtual void Close() = 0;
};

// What the learner sends and receives.
class LearnerChannel {
 public:
  virtual ~LearnerChannel() = default;
  // The next fragment (or part); false on timeout or once closed.
  virtual bool Take(Fragment* fragment, std::chrono::milliseconds timeout) = 0;
  virtual void PublishPolicy(std::shared_ptr<const PolicySnapshot> policy) = 0;
  // The actors heard from within the last kActorTimeout.
  virtual std::vector<ActorStatus> Actors() = 0;
  // What the channel itself dropped, by reason, before Take saw it.
  virtual std::map<std::string, int64_t> Rejected() = 0;
  virtual void Close() = 0;

  // An actor whose last heartbeat is older is gone.
  static constexpr std::chrono::seconds kActorTimeout{3};
};

// The actors in `seen` heard from within kActorTimeout of `now`; the others are erased.
inline std::vector<ActorStatus> LiveActors(std::map<uint64_t, ActorStatus>* seen,
                                           std::chrono::steady_clock::time_point now) {
  std::vector<ActorStatus> live;
  for (auto it = seen->begin(); it != seen->end();) {
    if (now - it->second.last_seen > LearnerChannel::kActorTimeout) {
      it = seen->erase(it);
    } else {
      live.push_back(it->second);
      ++it;
    }
  }
  return live;
}

}  // namespace swarm
