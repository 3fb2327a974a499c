// Obstacle shapes as plain geometry: distance queries shared by the voxel grid, the
// position randomiser and scenario validation.
#pragma once

#include <vector>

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

// An axis-aligned box by its centre and full extents.
struct BoxSpec {
  Vec3f center, size;
};

// A wall across the arena [0, arena]^3, perpendicular to x at `x`, `thickness` thick, with
// the opening y in [y0, y1], z in [z0, z1] left free: the strips beside the opening along y
// (the whole height), then those below and above it; empty strips are left out.
std::vector<BoxSpec> WallWithOpening(float x, float thickness, float arena, float y0, float y1,
                                     float z0, float z1);

}  // namespace swarm
