#include "learner/intake.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace swarm {
namespace {

constexpr std::array<const char*, static_cast<size_t>(Rejection::kCount)> kNames = {
    "none",           "incarnation",  "step-count",     "agent-count",
    "obs-size",       "act-size",     "part-index",     "sequence-length",
    "initial-state",  "obs-length",   "actions-length", "logp-length",
    "rewards-length", "dones-length", "done-flag",      "final-obs-length",
    "non-finite",     "action-range", "reward-range",   "obs-range",
    "logp-range",     "sequence",     "policy-lag"};

bool Finite(const std::vector<float>& v) {
  return std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); });
}

bool Within(const std::vector<float>& v, float bound) {
  return std::all_of(v.begin(), v.end(), [bound](float x) { return std::abs(x) <= bound; });
}

}  // namespace

const char* RejectionName(Rejection r) { return kNames[static_cast<size_t>(r)]; }

Intake::Intake(const TrainConfig& config, int obs_size, int act_size)
    : config_(config),
      obs_size_(obs_size),
      act_size_(act_size),
      max_lag_(config.synchronous() ? 0 : config.max_policy_lag()) {}

Rejection Intake::CheckShape(const Fragment& f) const {
  const Network& net = config_.network();
  // Recurrent policies: whole sequences, each with its initial state (h and c per agent).
  const int seq = net.lstm_size() > 0 ? net.sequence_length() : 0;
  if (f.actor == 0) return Rejection::kIncarnation;
  if (f.steps <= 0 || f.steps > config_.time_horizon()) return Rejection::kSteps;
  if (f.agents <= 0 || f.agents > kMaxAgents) return Rejection::kAgents;
  if (f.obs_size != obs_size_) return Rejection::kObsSize;
  if (f.act_size != act_size_) return Rejection::kActSize;
  if (f.parts == 0 || f.part >= f.parts) return Rejection::kPart;
  if (seq > 0 && f.steps % seq != 0) return Rejection::kSequenceLength;
  const size_t n = static_cast<size_t>(f.steps) * f.agents;
  const size_t state =
      seq > 0 ? static_cast<size_t>(f.steps / seq) * f.agents * 2 * net.lstm_size() : 0;
  if (f.initial_state.size() != state) return Rejection::kInitialState;
  if (f.obs.size() != (n + f.agents) * obs_size_) return Rejection::kObsLength;
  if (f.actions.size() != n * act_size_) return Rejection::kActionsLength;
  if (f.logp.size() != n) return Rejection::kLogpLength;
  if (f.rewards.size() != n) return Rejection::kRewardsLength;
  if (f.dones.size() != n) return Rejection::kDonesLength;
  if (std::any_of(f.dones.begin(), f.dones.end(), [](uint8_t d) { return d > 1; }))
    return Rejection::kDoneFlag;
  const auto ended = static_cast<size_t>(std::count(f.dones.begin(), f.dones.end(), 1));
  if (f.final_obs.size() != ended * obs_size_) return Rejection::kFinalObsLength;
  return Rejection::kNone;
}

Rejection Intake::CheckValues(const Fragment& f) const {
  if (!Finite(f.obs) || !Finite(f.actions) || !Finite(f.logp) || !Finite(f.rewards) ||
      !Finite(f.final_obs) || !Finite(f.initial_state) || !Finite(f.episode_returns))
    return Rejection::kNonFinite;
  if (!Within(f.actions, kMaxAction)) return Rejection::kActionRange;
  if (!Within(f.rewards, kMaxReward)) return Rejection::kRewardRange;
  if (!Within(f.obs, kMaxObservation) || !Within(f.final_obs, kMaxObservation))
    return Rejection::kObsRange;
  if (!Within(f.logp, kMaxLogp)) return Rejection::kLogpRange;
  return Rejection::kNone;
}

Rejection Intake::CheckOrder(const Fragment& f, int64_t version) {
  // A repeat or an old sequence number is dropped; a gap (parts lost on the way) is counted
  // and the fragment kept.
  auto [it, fresh] = next_sequence_.try_emplace(f.actor, f.sequence);
  if (!fresh && f.sequence < it->second) return Rejection::kSequence;
  if (!fresh && f.sequence > it->second) ++sequence_gaps_;
  it->second = f.sequence + 1;
  if (f.policy_version > version || version - f.policy_version > max_lag_)
    return Rejection::kPolicyLag;
  return Rejection::kNone;
}

Rejection Intake::Check(const Fragment& f, int64_t version) {
  Rejection r = CheckShape(f);
  if (r == Rejection::kNone) r = CheckValues(f);
  if (r == Rejection::kNone) r = CheckOrder(f, version);
  if (r == Rejection::kNone) return r;
  const auto i = static_cast<size_t>(r);
  ++counts_[i];
  ++total_;
  int64_t repeats = 0;
  // Policy lag is flow control, not bad input: a slow update drops stale parts.
  const auto level = r == Rejection::kPolicyLag ? spdlog::level::info : spdlog::level::warn;
  if (warnings_[i].Due(&repeats))
    spdlog::log(level, "rejected a fragment of actor {:016x} (sequence {}, version {} at {}): {}{}",
                f.actor, f.sequence, f.policy_version, version, RejectionName(r),
                repeats > 0 ? fmt::format(" ({} more since the last warning)", repeats) : "");
  return r;
}

std::map<std::string, int64_t> Intake::Rejected() const {
  std::map<std::string, int64_t> out;
  for (size_t i = 1; i < counts_.size(); ++i)
    if (counts_[i] > 0) out[kNames[i]] = counts_[i];
  return out;
}

}  // namespace swarm
