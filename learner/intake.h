// The learner's intake: what a fragment must satisfy before it reaches a trainer's buffer.
// Each check has its own rejection reason, counted under its own name (the progress line,
// status.json, the log); a fragment that fails is dropped, never thrown.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>

#include "common/log.h"
#include "common/messages.h"
#include "idl/train_config.pb.h"

namespace swarm {

enum class Rejection {
  kNone,
  kIncarnation,     // actor id 0
  kSteps,           // steps <= 0 or beyond the config's time_horizon
  kAgents,          // agents <= 0 or beyond kMaxAgents
  kObsSize,         // not the run's observation size
  kActSize,         // not the run's action size
  kPart,            // parts == 0 or part >= parts
  kSequenceLength,  // recurrent: steps not a whole number of sequences
  kInitialState,    // recurrent state of the wrong length
  kObsLength,       // obs is not (steps + 1) x agents x obs_size
  kActionsLength,   // actions is not steps x agents x act_size
  kLogpLength,      // logp is not steps x agents
  kRewardsLength,   // rewards is not steps x agents
  kDonesLength,     // dones is not steps x agents
  kDoneFlag,        // a done flag other than 0 or 1
  kFinalObsLength,  // final_obs is not one row per done entry
  kNonFinite,       // a NaN or an infinity in any array
  kActionRange,     // |action| > kMaxAction
  kRewardRange,     // |reward| > kMaxReward
  kObsRange,        // |observation| > kMaxObservation (obs or final_obs)
  kLogpRange,       // |log-probability| > kMaxLogp
  kSequence,        // a sequence number repeated or older than the last
  kPolicyLag,       // made by a future version, or more than max_policy_lag versions ago
  kCount,
};

// The name counted and printed for `r` ("policy-lag", "obs-length", ...).
const char* RejectionName(Rejection r);

class Intake {
 public:
  // `obs_size` and `act_size` are the run's; limits come from `config`.
  Intake(const TrainConfig& config, int obs_size, int act_size);

  // The first check `f` fails, or kNone; counts and logs (rate-limited) what it rejects. The
  // sequence check also records the actor's next sequence number.
  Rejection Check(const Fragment& f, int64_t version);

  int64_t rejected(Rejection r) const { return counts_[static_cast<size_t>(r)]; }
  int64_t rejected_total() const { return total_; }
  // Every reason that rejected something, by name.
  std::map<std::string, int64_t> Rejected() const;
  // Fragments kept although parts before them were lost (a gap in sequence numbers).
  int64_t sequence_gaps() const { return sequence_gaps_; }

  static constexpr int kMaxAgents = 1 << 16;
  // Sampled actions are Gaussian around a mean in about [-1, 1] (ppo.bound_coef) with a
  // standard deviation below e^4 (actors refuse weights past it, common/policy.h);
  // rewards per step are sums of a few O(1) terms and penalties.
  static constexpr float kMaxAction = 100, kMaxReward = 1e4f, kMaxObservation = 1e6f,
                         kMaxLogp = 1e4f;

 private:
  Rejection CheckShape(const Fragment& f) const;
  Rejection CheckValues(const Fragment& f) const;
  Rejection CheckOrder(const Fragment& f, int64_t version);

  const TrainConfig config_;
  const int obs_size_, act_size_;
  const int max_lag_;
  std::array<int64_t, static_cast<size_t>(Rejection::kCount)> counts_{};
  std::array<log::RateLimited, static_cast<size_t>(Rejection::kCount)> warnings_{};
  int64_t total_ = 0, sequence_gaps_ = 0;
  std::map<uint64_t, uint64_t> next_sequence_;  // per actor incarnation
};

}  // namespace swarm
