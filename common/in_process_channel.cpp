#include "common/in_process_channel.h"

#include <utility>

namespace swarm {

InProcessChannel::InProcessChannel(size_t capacity, RunSpec spec)
    : capacity_(capacity), spec_(std::move(spec)) {}

bool InProcessChannel::WaitRunSpec(RunSpec* spec, const std::atomic<bool>& stop) {
  std::lock_guard lock(mu_);
  if (closed_ || stop) return false;
  *spec = spec_;
  return true;
}

bool InProcessChannel::Publish(Fragment fragment) {
  std::unique_lock lock(mu_);
  space_.wait(lock, [&] { return closed_ || queue_.size() < capacity_; });
  if (closed_) return false;
  queue_.push_back(std::move(fragment));
  ready_.notify_one();
  return true;
}

std::shared_ptr<const PolicySnapshot> InProcessChannel::LatestPolicy() {
  std::lock_guard lock(mu_);
  return policy_;
}

std::shared_ptr<const PolicySnapshot> InProcessChannel::WaitPolicy(
    int64_t version, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  const auto ready = [&] { return closed_ || (policy_ && policy_->version >= version); };
  if (timeout == kWaitForever)
    policy_changed_.wait(lock, ready);
  else
    policy_changed_.wait_for(lock, timeout, ready);
  return closed_ ? nullptr : policy_;
}

void InProcessChannel::Heartbeat(const ActorStatus& status) {
  std::lock_guard lock(mu_);
  ActorStatus& a = actors_[status.actor];
  a = status;
  a.last_seen = std::chrono::steady_clock::now();
}

bool InProcessChannel::LearnerPresent() {
  std::lock_guard lock(mu_);
  return !closed_;
}

bool InProcessChannel::Take(Fragment* fragment, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  if (!ready_.wait_for(lock, timeout, [&] { return closed_ || !queue_.empty(); }) || closed_)
    return false;
  *fragment = std::move(queue_.front());
  queue_.pop_front();
  space_.notify_one();
  return true;
}

void InProcessChannel::PublishPolicy(std::shared_ptr<const PolicySnapshot> policy) {
  std::lock_guard lock(mu_);
  policy_ = std::move(policy);
  policy_changed_.notify_all();
}

std::vector<ActorStatus> InProcessChannel::Actors() {
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard lock(mu_);
  return LiveActors(&actors_, now);
}

void InProcessChannel::Close() {
  std::lock_guard lock(mu_);
  closed_ = true;
  ready_.notify_all();
  space_.notify_all();
  policy_changed_.notify_all();
}

}  // namespace swarm
