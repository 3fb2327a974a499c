// Obstacle shapes as plain geometry: distance queries shared by the voxel grid, the
// position randomiser and scenario validation.
#pragma once

#include "idl/scenario.pb.h"
#include "world/vec.h"

namespace swarm {

struct ShapeGeom {
  Shape shape = BOX;
  Vec3f center;
  Vec3f half;  // half extents; for SPHERE half.x is the radius; CYLINDER: half.x radius, half.z
};

inline Vec3f ToVec(const swarm::Vec3& v) { return {v.x(), v.y(), v.z()}; }

ShapeGeom MakeShape(Shape shape, const Vec3f& center, const Vec3f& size);

// Distance from p to the surface of the shape; 0 inside.
float DistanceToShape(const ShapeGeom& g, const Vec3f& p);

// Half extents of the shape's axis-aligned bounding box.
Vec3f HalfExtents(const ShapeGeom& g);

}  // namespace swarm
