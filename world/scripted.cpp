#include "world/scripted.h"

#include <algorithm>

namespace swarm {

void ScriptedActions(const World& world, std::span<float> actions, const ScriptedParams& p) {
  const Scenario& s = world.scenario();
  const float ds = s.sensing().safe_distance(), dc = s.sensing().comm_radius();
  const float preferred = ds + p.band * (dc - ds);
  const float sep = p.separation_range * ds;
  const int j_count = s.sensing().tof_sensors();
  const auto pos = world.agent_positions();
  const auto tof = world.tof();
  const auto dirs = world.tof_directions();
  for (int a = 0; a < world.num_agents(); ++a) {
    const Vec3f me = pos[a];
    const Vec3f target = world.target_positions()[world.agent_target()[a]];
    const float b = world.target_distance()[a];
    Vec3f v;
    if (b > preferred) {
      v = world.target_direction()[a] * std::clamp((b - preferred) / 3.0f, 0.0f, 1.0f);
    } else {
      const float e = Distance(me, target);
      v = Normalized(me - target) * std::clamp((preferred - e) / preferred, 0.0f, 1.0f);
    }
    for (int x = 0; x < world.num_agents(); ++x) {
      if (x == a) continue;
      const float d = Distance(me, pos[x]);
      if (d < sep) v += Normalized(me - pos[x]) * (p.separation_gain * (sep - d) / ds);
    }
    for (int j = 0; j < j_count; ++j) {
      const float t = tof[static_cast<size_t>(a) * j_count + j];
      if (t > 0) v -= dirs[j] * (p.avoidance_gain * t * t);
    }
    // Stay inside the arena: push back within one unit of a face.
    const float arena = s.arena_size();
    for (int k = 0; k < 3; ++k) {
      if (me[k] < 1.0f) v[k] += 1.0f - me[k];
      if (me[k] > arena - 1.0f) v[k] -= me[k] - (arena - 1.0f);
    }
    const float n = Norm(v);
    if (n > 1) v = v * (1.0f / n);
    actions[3 * a] = v.x, actions[3 * a + 1] = v.y, actions[3 * a + 2] = v.z;
  }
}

}  // namespace swarm
