// The scripted baseline controller: follow the distance field towards the assigned target
// until inside the surround band, keep D_s from neighbours, stay with the sub-swarm,
// steer away from ToF hits.
// Used to test the world and as the reference a learned policy is compared with.
#pragma once

#include <span>

#include "world/world.h"

namespace swarm {

struct ScriptedParams {
  // Preferred distance to the target, as a fraction of the way from D_s to D_c.
  float band = 0.4f;
  // Separation starts at this multiple of D_s.
  float separation_range = 1.15f;
  float separation_gain = 1.5f;
  float cohesion_gain = 1.0f;
  float avoidance_gain = 2.5f;
  // ToF hits closer than this push the drone away.
  float avoid_distance = 2.0f;
};

// Writes one action in [-1, 1]^3 per agent of `world` into `actions`.
void ScriptedActions(const World& world, std::span<float> actions,
                     const ScriptedParams& params = {});

}  // namespace swarm
