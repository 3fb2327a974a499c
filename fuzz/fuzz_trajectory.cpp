// A trajectory fragment as the learner's channel hands it over (every field from the wire,
// any length), through the learner's intake; what it keeps has the run's shape.
#include <cstdlib>

#include "fuzz/fuzz.h"
#include "learner/intake.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  swarm::fuzz::Bytes in(data, size);
  static const swarm::TrainConfig config = [] {
    swarm::TrainConfig c;
    c.mutable_network()->add_hidden(8);
    c.set_time_horizon(16);
    return c;
  }();
  constexpr int kObs = 3, kAct = 3;
  static swarm::Intake intake(config, kObs, kAct);
  swarm::Fragment f;
  f.actor = in.Take<uint8_t>();
  f.sequence = in.Take<uint8_t>();
  f.policy_version = in.Take<int8_t>();
  f.steps = in.Take<int32_t>();
  f.agents = in.Take<int32_t>();
  f.obs_size = in.Take<int32_t>();
  f.act_size = in.Take<int32_t>();
  f.part = in.Take<uint32_t>();
  f.parts = in.Take<uint32_t>();
  f.obs = in.Floats(in.Count(256));
  f.actions = in.Floats(in.Count(128));
  f.logp = in.Floats(in.Count(64));
  f.rewards = in.Floats(in.Count(64));
  f.dones.resize(in.Count(64));
  for (auto& d : f.dones) d = in.Take<uint8_t>();
  f.final_obs = in.Floats(in.Count(64));
  f.episode_returns = in.Floats(in.Count(8));
  f.initial_state = in.Floats(in.Count(64));
  if (intake.Check(f, 0) == swarm::Rejection::kNone) {
    // Kept: the sizes the trainer relies on hold.
    const size_t rows = static_cast<size_t>(f.steps) * f.agents;
    if (f.obs.size() != (rows + f.agents) * kObs || f.actions.size() != rows * kAct ||
        f.rewards.size() != rows || f.dones.size() != rows || f.logp.size() != rows)
      std::abort();
  }
  return 0;
}
