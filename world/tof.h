// The ToF sensors of Eq. 3: J rays per agent against the obstacles, with exact ray-shape
// distances (slab method for boxes, closed forms for spheres and z-axis cylinders with their
// caps) and one broadphase query per agent for the obstacles the rays can reach.
// Bullet stays in tof.cpp: the header only names its broadphase interface.
#pragma once

#include <algorithm>
#include <span>
#include <vector>

#include "world/geometry.h"
#include "world/vec.h"

class btBroadphaseInterface;

namespace swarm {

// Distance t >= 0 along origin + t * dir (dir a unit vector) to where the ray first meets the
// solid shape g, or -1 when it never does. A ray that starts inside g or on its surface meets
// it at 0: a drone inside an obstacle reads contact (TofReading 1).
float RayShapeDistance(const ShapeGeom& g, const Vec3f& origin, const Vec3f& dir);

class TofSensors {
 public:
  // `directions`: the J unit rays (TofDirections); `range`: D_sen.
  TofSensors(std::span<const Vec3f> directions, float range);

  // Eq. 3 for an agent at `origin`: out[j] = TofReading(distance along direction j to the
  // nearest obstacle, range), 0 when none is within range. The candidates come from one
  // aabbTest of the sensing sphere's bounding box: proxies in `obstacle_group` whose
  // collision object's user index 2 is its index in `obstacles`. The proxies' AABBs must hold
  // the obstacles' current shapes (Bullet's do after addRigidBody and after each
  // stepSimulation, kinematic bodies included). Allocation-free once the candidate buffer has
  // grown to obstacles.size().
  // Returns Eq. 7's sum of the obstacles' readings (the arena's walls left out), each as
  // Eq. 3 would read it with the range `safety_range` (SetSafetyRange; D_sen by default).
  float Read(btBroadphaseInterface& broadphase, int obstacle_group,
             std::span<const ShapeGeom> obstacles, const Vec3f& origin, std::span<float> out);

  // The same readings among the given obstacle indices (no broadphase).
  float ReadAmong(std::span<const ShapeGeom> obstacles, std::span<const int> candidates,
                  const Vec3f& origin, std::span<float> out);

  // Also sense the inside of the arena's walls, the cube [0, edge]^3 (the paper's "outer
  // boundary", Fig. 4); edge <= 0 (the default) senses obstacles only.
  void SenseArena(float edge) { arena_ = edge; }

  // The range of the readings that Read sums for R_s, at most D_sen (rewards.safety_range).
  void SetSafetyRange(float range) { safety_range_ = std::min(range, range_); }

  // Obstacles the last Read kept after the broadphase query (within range of the origin).
  std::span<const int> candidates() const { return candidates_; }
  std::span<const Vec3f> directions() const { return dirs_; }
  float range() const { return range_; }

 private:
  std::vector<Vec3f> dirs_;
  std::vector<Vec3f> inv_;   // 1 / dir per component (inf where the component is 0)
  std::vector<float> best_;  // nearest hit so far per ray
  std::vector<int> candidates_;
  float range_;
  float arena_ = 0;
  float safety_range_;
};

}  // namespace swarm
