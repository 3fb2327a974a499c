// Both ends of the channel in one process: the learner's actor threads (--local-actors),
// tests and benchmarks. A bounded queue of fragments, the newest policy, and the actors'
// heartbeats.
#pragma once

#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>

#include "common/channel.h"

namespace swarm {

class InProcessChannel : public ActorChannel, public LearnerChannel {
 public:
  // `spec` is what WaitRunSpec hands out; `capacity` the fragments queued before Publish
  // blocks.
  explicit InProcessChannel(size_t capacity = 64, RunSpec spec = {});

  bool WaitRunSpec(RunSpec* spec, const std::atomic<bool>& stop) override;
  bool Publish(Fragment fragment) override;
  std::shared_ptr<const PolicySnapshot> LatestPolicy() override;
  using ActorChannel::WaitPolicy;
  std::shared_ptr<const PolicySnapshot> WaitPolicy(int64_t version,
                                                   std::chrono::milliseconds timeout) override;
  void Heartbeat(const ActorStatus& status) override;
  // True until closed: the learner owns the channel.
  bool LearnerPresent() override;

  bool Take(Fragment* fragment, std::chrono::milliseconds timeout) override;
  void PublishPolicy(std::shared_ptr<const PolicySnapshot> policy) override;
  std::vector<ActorStatus> Actors() override;
  // Nothing is dropped in one process: always empty.
  std::map<std::string, int64_t> Rejected() override { return {}; }

  void Close() override;

 private:
  const size_t capacity_;
  const RunSpec spec_;
  std::mutex mu_;
  std::condition_variable ready_, space_, policy_changed_;
  std::deque<Fragment> queue_;
  std::shared_ptr<const PolicySnapshot> policy_;
  std::map<uint64_t, ActorStatus> actors_;
  bool closed_ = false;
};

}  // namespace swarm
