// What actors and the learner exchange, and the interface they exchange it through. The
// in-process implementation (InProcessTransport) serves --local-actors; the DDS one comes
// with the distributed actors.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace swarm {

// `steps` steps of `agents` agents, step-major: entry (t, a) is at t * agents + a.
struct Fragment {
  uint64_t actor = 0;     // the actor's random incarnation id
  uint64_t sequence = 0;  // per actor, from 0
  int64_t policy_version = 0;
  int steps = 0, agents = 0, obs_size = 0, act_size = 0;
  std::vector<float> obs;      // (steps + 1) x agents x obs_size, raw; the last row bootstraps
  std::vector<float> actions;  // steps x agents x act_size, as sampled (before clamping)
  std::vector<float> logp;     // behaviour log-probabilities, steps x agents
  std::vector<float> rewards;  // steps x agents
  std::vector<uint8_t> dones;  // steps x agents: the episode ended after this step
  // The last observation of each ended episode, one row per done entry in (t, a) order:
  // episodes end at the time limit, so the learner bootstraps from these.
  std::vector<float> final_obs;
  // Mean per-agent return of each episode that ended in this fragment.
  std::vector<float> episode_returns;
  // Recurrent policies: per sequence (sequence_length steps) and agent, the hidden and cell
  // state entering the sequence's first step.
  std::vector<float> initial_state;
  // A transport may carry a fragment as several parts (agent ranges): part of parts.
  uint32_t part = 0, parts = 1;
};

// The policy an actor needs: flattened policy parameters and the observation normaliser.
struct PolicySnapshot {
  int64_t version = 0;
  // Agent-steps the learner asks of each actor's next fragments (0: a whole buffer): its
  // buffer shared among the actors, so that every update draws on all of them.
  int64_t fragment_samples = 0;
  std::vector<float> weights;
  std::vector<float> obs_mean, obs_inv_std;  // empty: no normalisation
};

// What the learner knows of a live actor (from its heartbeats).
struct ActorInfo {
  uint64_t actor = 0;
  int64_t policy_version = 0;
  uint64_t steps = 0, fragments = 0;
  double steps_per_second = 0;
  uint32_t envs = 0, agents = 0;
  std::chrono::steady_clock::time_point last_seen;
};

// WaitPolicy's timeout for no time limit.
inline constexpr std::chrono::milliseconds kWaitForever = std::chrono::milliseconds::max();

class Transport {
 public:
  virtual ~Transport() = default;
  // Actor side. Blocks while the learner's queue is full (backpressure); false when the
  // transport is closed.
  virtual bool Publish(Fragment fragment) = 0;
  virtual std::shared_ptr<const PolicySnapshot> LatestPolicy() = 0;
  // Waits until a policy with version >= `version` is published (over DDS, also any weights
  // of a restarted learner), or `timeout` has passed; then the newest policy, after a timeout
  // perhaps older than `version` (or null, if there is none yet). Null when closed.
  virtual std::shared_ptr<const PolicySnapshot> WaitPolicy(int64_t version,
                                                           std::chrono::milliseconds timeout) = 0;
  std::shared_ptr<const PolicySnapshot> WaitPolicy(int64_t version) {
    return WaitPolicy(version, kWaitForever);
  }
  // Learner side. False on timeout or when closed.
  virtual bool Take(Fragment* fragment, std::chrono::milliseconds timeout) = 0;
  virtual void PublishPolicy(std::shared_ptr<const PolicySnapshot> policy) = 0;
  virtual void Close() = 0;
  // Learner side: the actors heard from recently, and what the transport itself dropped
  // (by reason) before Take saw it.
  virtual std::vector<ActorInfo> Actors() { return {}; }
  virtual std::map<std::string, int64_t> Rejected() { return {}; }
};

class InProcessTransport : public Transport {
 public:
  explicit InProcessTransport(size_t capacity = 64) : capacity_(capacity) {}

  bool Publish(Fragment fragment) override {
    std::unique_lock lock(mu_);
    space_.wait(lock, [&] { return closed_ || queue_.size() < capacity_; });
    if (closed_) return false;
    queue_.push_back(std::move(fragment));
    ready_.notify_one();
    return true;
  }
  std::shared_ptr<const PolicySnapshot> LatestPolicy() override {
    std::lock_guard lock(mu_);
    return policy_;
  }
  using Transport::WaitPolicy;
  std::shared_ptr<const PolicySnapshot> WaitPolicy(int64_t version,
                                                   std::chrono::milliseconds timeout) override {
    std::unique_lock lock(mu_);
    const auto ready = [&] { return closed_ || (policy_ && policy_->version >= version); };
    if (timeout == kWaitForever)
      policy_changed_.wait(lock, ready);
    else
      policy_changed_.wait_for(lock, timeout, ready);
    return closed_ ? nullptr : policy_;
  }
  bool Take(Fragment* fragment, std::chrono::milliseconds timeout) override {
    std::unique_lock lock(mu_);
    if (!ready_.wait_for(lock, timeout, [&] { return closed_ || !queue_.empty(); }) || closed_)
      return false;
    *fragment = std::move(queue_.front());
    queue_.pop_front();
    space_.notify_one();
    return true;
  }
  void PublishPolicy(std::shared_ptr<const PolicySnapshot> policy) override {
    std::lock_guard lock(mu_);
    policy_ = std::move(policy);
    policy_changed_.notify_all();
  }
  void Close() override {
    std::lock_guard lock(mu_);
    closed_ = true;
    ready_.notify_all();
    space_.notify_all();
    policy_changed_.notify_all();
  }

 private:
  const size_t capacity_;
  std::mutex mu_;
  std::condition_variable ready_, space_, policy_changed_;
  std::deque<Fragment> queue_;
  std::shared_ptr<const PolicySnapshot> policy_;
  bool closed_ = false;
};

}  // namespace swarm
