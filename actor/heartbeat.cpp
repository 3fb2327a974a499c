#include "actor/heartbeat.h"

#include <spdlog/spdlog.h>

#include <map>
#include <stdexcept>

#include "common/atomic_file.h"

namespace swarm {
namespace {

// `refused`: the weights and RunSpecs the channel refused, by reason.
std::string StatusJson(const ActorStatus& a, bool learner_present, double elapsed_s,
                       const std::map<std::string, int64_t>& refused) {
  std::string reasons;
  for (const auto& [why, n] : refused)
    reasons += fmt::format("{}\"{}\": {}", reasons.empty() ? "" : ", ", why, n);
  return fmt::format(
      "{{\"incarnation\": \"{:016x}\", \"steps\": {}, \"steps_per_second\": {:.1f}, "
      "\"fragments\": {}, \"policy_version\": {}, \"learner_present\": {}, "
      "\"elapsed_s\": {:.1f}, \"refused\": {{{}}}}}\n",
      a.actor, a.steps, a.steps_per_second, a.fragments, a.policy_version,
      learner_present ? "true" : "false", elapsed_s, reasons);
}

}  // namespace

Heartbeat::Heartbeat(const Actor& actor, ActorChannel* channel, std::string status_path)
    : actor_(actor),
      channel_(channel),
      status_path_(std::move(status_path)),
      started_(std::chrono::steady_clock::now()),
      last_(started_) {
  thread_ = std::thread([this] {
    while (!done_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
      const auto now = std::chrono::steady_clock::now();
      if (now - last_ >= std::chrono::seconds(1)) Beat(now);
    }
  });
}

Heartbeat::~Heartbeat() {
  done_ = true;
  thread_.join();
}

void Heartbeat::Beat(std::chrono::steady_clock::time_point now) {
  ActorStatus a = actor_.Status();
  a.steps_per_second = (static_cast<int64_t>(a.steps) - last_steps_) /
                       std::chrono::duration<double>(now - last_).count();
  last_ = now;
  last_steps_ = static_cast<int64_t>(a.steps);
  int64_t repeats = 0;
  bool present = false;
  try {
    channel_->Heartbeat(a);
    present = channel_->LearnerPresent();
  } catch (const std::runtime_error& e) {  // DdsError: logged, the next beat tries again
    if (send_failures_.Due(&repeats))
      spdlog::warn("heartbeat: {} ({} more since the last warning)", e.what(), repeats);
  }
  ++tick_;
  if (!status_path_.empty()) {
    const std::string error = WriteFileAtomically(
        status_path_, StatusJson(a, present, std::chrono::duration<double>(now - started_).count(),
                                 channel_->Refused()));
    if (!error.empty() && write_failures_.Due(&repeats))
      spdlog::warn("cannot write the status file: {} ({} more since the last warning)", error,
                   repeats);
  }
  if (tick_ % 10 == 0)
    spdlog::info("{} agent-steps, {:.0f}/s, {} fragments, policy v{}{}", a.steps,
                 a.steps_per_second, a.fragments, a.policy_version,
                 present ? "" : "  (waiting for the learner)");
}

}  // namespace swarm
