#include "world/geometry.h"

#include <algorithm>
#include <cmath>

namespace swarm {

ShapeGeom MakeShape(Shape shape, const Vec3f& center, const Vec3f& size) {
  ShapeGeom g{shape, center, size * 0.5f};
  if (shape == SPHERE) g.half = {size.x * 0.5f, size.x * 0.5f, size.x * 0.5f};
  if (shape == CYLINDER) g.half = {size.x * 0.5f, size.x * 0.5f, size.z * 0.5f};
  return g;
}

Vec3f HalfExtents(const ShapeGeom& g) { return g.half; }

float DistanceToShape(const ShapeGeom& g, const Vec3f& p) {
  const Vec3f d = p - g.center;
  switch (g.shape) {
    case SPHERE:
      return std::max(0.0f, Norm(d) - g.half.x);
    case CYLINDER: {
      const float radial = std::max(0.0f, std::hypot(d.x, d.y) - g.half.x);
      const float axial = std::max(0.0f, std::fabs(d.z) - g.half.z);
      return std::hypot(radial, axial);
    }
    case BOX:
    default: {
      const Vec3f out{std::max(0.0f, std::fabs(d.x) - g.half.x),
                      std::max(0.0f, std::fabs(d.y) - g.half.y),
                      std::max(0.0f, std::fabs(d.z) - g.half.z)};
      return Norm(out);
    }
  }
}

std::vector<BoxSpec> WallWithOpening(float x, float thickness, float arena, float y0, float y1,
                                     float z0, float z1) {
  std::vector<BoxSpec> boxes;
  auto strip = [&](float ylo, float yhi, float zlo, float zhi) {
    if (yhi > ylo && zhi > zlo)
      boxes.push_back({{x, (ylo + yhi) / 2, (zlo + zhi) / 2}, {thickness, yhi - ylo, zhi - zlo}});
  };
  strip(0, y0, 0, arena);
  strip(y1, arena, 0, arena);
  strip(y0, y1, 0, z0);
  strip(y0, y1, z1, arena);
  return boxes;
}

}  // namespace swarm
