// Weights as an actor receives them: SnapshotRefusal (DdsActorChannel's check), then, for
// what passes, the policy loaded and acting on observations from the input.
#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "common/policy.h"
#include "fuzz/fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  swarm::fuzz::Bytes in(data, size);
  static const swarm::RunSpec spec = [] {
    swarm::RunSpec s;
    s.obs_size = 4;
    s.act_size = 3;
    s.config.mutable_network()->add_hidden(5);
    return s;
  }();
  static const int64_t count = swarm::GaussianPolicy::CountWeights(spec);
  swarm::PolicySnapshot p;
  const size_t n = in.Take<uint8_t>() % 4 == 0 ? in.Count(200) : static_cast<size_t>(count);
  p.weights = in.Floats(n);
  if (in.Take<uint8_t>() % 2) {
    p.obs_mean = in.Floats(in.Count(8));
    p.obs_inv_std = in.Floats(in.Count(8));
  }
  if (swarm::SnapshotRefusal(p, count, spec.obs_size, swarm::LogStdWeights(spec)) != nullptr)
    return 0;
  swarm::Rng rng(1);
  swarm::GaussianPolicy policy(spec.obs_size, spec.act_size, spec.config.network(), &rng);
  if (!policy.Load(p)) std::abort();  // what the check accepts must load
  std::vector<float> obs = in.Floats(2 * spec.obs_size), actions(2 * spec.act_size), logp(2);
  for (float& o : obs)  // the world's are finite and bounded (the intake's kMaxObservation)
    o = std::isfinite(o) ? std::clamp(o, -1e6f, 1e6f) : 0;
  policy.Act(obs, 2, &rng, true, actions, logp);
  for (float a : actions)
    if (!std::isfinite(a)) std::abort();  // bounded weights act finitely
  return 0;
}
