// What crosses between the actors and the learner, whatever carries it (common/channel.h):
// trajectory fragments, policy snapshots, the run spec and the actors' status. The wire
// forms are in idl/swarm.idl; these are the in-memory forms both ends use.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "idl/scenario.pb.h"
#include "idl/train_config.pb.h"

namespace swarm {

// The action of one agent: the paper's delta vector u in [-1, 1]^3 (Eq. 4).
inline constexpr int kActionSize = 3;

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
  // A channel may carry a fragment as several parts (agent ranges): part of parts.
  uint32_t part = 0, parts = 1;
};

// The policy an actor needs: flattened policy parameters and the observation normaliser.
struct PolicySnapshot {
  int64_t version = 0;
  // Agent-steps the learner asks of each actor's next fragments (0: a whole buffer): its
  // buffer shared among the actors, so that every update draws on all of them.
  int64_t fragment_samples = 0;
  // How far the run has come: the learner's agent-steps over the steps it trains for, 0-1.
  // Training mixtures with stages (Scenario.from_progress) pick their members by it.
  float progress = 0;
  std::vector<float> weights;
  std::vector<float> obs_mean, obs_inv_std;  // empty: no normalisation
};

// The run an actor joins: what the learner publishes first.
struct RunSpec {
  std::string run_id;
  uint64_t learner = 0;  // the learner's incarnation
  int obs_size = 0, act_size = kActionSize;
  Scenario scenario;
  TrainConfig config;
};

// An actor's heartbeat, and what the learner keeps of it.
struct ActorStatus {
  uint64_t actor = 0;
  int64_t policy_version = 0;
  uint64_t steps = 0, fragments = 0;
  double steps_per_second = 0;
  uint32_t envs = 0, agents = 0;
  std::chrono::steady_clock::time_point last_seen;  // set by the learner's end
};

}  // namespace swarm
