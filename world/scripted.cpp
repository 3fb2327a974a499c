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
    // Cohesion: once at its target, drift towards the centre of the agents of the same
    // cluster (sub-swarm) when farther from it than the preferred distance, so sub-swarms
    // that share a cluster again merge into one.
    Vec3f centre;
    int mates = 0;
    for (int x = 0; x < world.num_agents(); ++x)
      if (world.agent_cluster()[x] == world.agent_cluster()[a]) centre += pos[x], ++mates;
    centre = centre * (1.0f / mates);
    const float to_centre = Distance(centre, me);
    if (b <= dc && to_centre > preferred)
      v += Normalized(centre - me) *
           (p.cohesion_gain * std::clamp((to_centre - preferred) / dc, 0.0f, 1.0f));
    const Vec3f plan = world.target_direction()[a];
    // ToF avoidance, only for hits within avoid_distance. When the sensor that looks most
    // along the planned direction sees nothing that close, the push may steer sideways but
    // not hold the drone back: that lets it slip through a hole along the distance field.
    const float t0 = 1.0f - p.avoid_distance / s.sensing().sensor_range();
    Vec3f avoid;
    int ahead = -1;
    for (int j = 0; j < j_count; ++j) {
      const float t = tof[static_cast<size_t>(a) * j_count + j];
      if (ahead < 0 || Dot(dirs[j], plan) > Dot(dirs[ahead], plan)) ahead = j;
      if (t > t0) {
        const float w = (t - t0) / (1.0f - t0);
        avoid -= dirs[j] * (p.avoidance_gain * w * w);
      }
    }
    const bool clear_ahead = ahead < 0 || tof[static_cast<size_t>(a) * j_count + ahead] <= t0;
    const float back = Dot(avoid, plan);
    if (clear_ahead && back < 0) avoid -= plan * back;
    v += avoid;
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
