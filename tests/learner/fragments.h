// Fragments for the learner's tests: every array of the right length and in range, so that a
// test changes only what it is about.
#pragma once

#include <cstddef>

#include "common/messages.h"

namespace swarm::testing {

// `steps` steps of `agents` agents of actor `actor`, made with policy `version`; no episode
// ends.
inline Fragment ValidFragment(int steps, int agents, int obs_size, int act_size,
                              uint64_t actor = 0xabc, int64_t version = 0) {
  Fragment f;
  f.actor = actor;
  f.policy_version = version;
  f.steps = steps, f.agents = agents, f.obs_size = obs_size, f.act_size = act_size;
  const size_t n = static_cast<size_t>(steps) * agents;
  f.obs.assign((n + agents) * obs_size, 0.5f);
  f.actions.assign(n * act_size, 0.1f);
  f.logp.assign(n, -1.0f);
  f.rewards.assign(n, 1.0f);
  f.dones.assign(n, 0);
  return f;
}

}  // namespace swarm::testing
