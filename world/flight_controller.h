// The drone's low-level flight controller and the air's drag, as pure functions: what turns
// an action u (Eq. 4) into a force. The controller is a saturated PI velocity loop that is
// given neither gravity nor drag (docs/paper-mapping.md, "Forces").
#pragma once

#include <algorithm>
#include <cmath>

#include "idl/scenario.pb.h"
#include "world/vec.h"

namespace swarm {

struct FlightController {
  float max_speed = 6;          // speed of a full action
  float max_acceleration = 12;  // the one thrust limit, per unit mass
  float inv_tau = 10;           // 1 / velocity_time_constant
  float ki = 0;                 // time_step / integral_time; 0: proportional only

  FlightController() = default;
  FlightController(const Agents& agents, float time_step)
      : max_speed(agents.max_speed()),
        max_acceleration(agents.max_acceleration()),
        inv_tau(1.0f / agents.velocity_time_constant()),
        ki(agents.integral_time() > 0 ? time_step / agents.integral_time() : 0.0f) {}

  // The thrust per unit mass for action `u` (clamped to [-1, 1], NaN read as 0) at velocity
  // `v`, updating the loop's `integral` (held while the thrust is saturated: anti-windup).
  // Saturation shortens the whole vector, the weight's support included: a drone that
  // hovers under gravity and is told to dash sideways tips its thrust and sinks until the
  // command eases (gravity shows; the policy has to cope). Giving the vertical axis or the
  // integral priority instead kept the height but bent zero-gravity manoeuvres: the figure
  // tests through exp4's hole and after the fast target failed with either.
  Vec3f Thrust(Vec3f u, Vec3f v, Vec3f* integral) const {
    for (int k = 0; k < 3; ++k) u[k] = std::isfinite(u[k]) ? std::clamp(u[k], -1.0f, 1.0f) : 0.0f;
    const Vec3f e = u * max_speed - v;
    const Vec3f next = *integral + e * ki;
    const Vec3f acc = (e + next) * inv_tau;
    const float norm = Norm(acc);
    if (norm > max_acceleration) return acc * (max_acceleration / norm);
    *integral = next;
    return acc;
  }
};

// Unity's rigidbody drag, per unit mass: v <- v (1 - dt drag) each step is the force
// -drag (v - air) for a drone moving at v through air moving at `air`.
inline Vec3f DragAcceleration(float drag, Vec3f v, Vec3f air) { return (v - air) * (-drag); }

}  // namespace swarm
