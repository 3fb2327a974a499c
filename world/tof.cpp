#include "world/tof.h"

#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "world/sensing.h"

namespace swarm {
namespace {

// Each kernel takes the ray's origin relative to the shape's centre, q, and returns the
// entry distance of the ray into the solid (0 from inside), -1 on a miss. The ray is the
// intersection of the shape's slabs and quadrics: it hits where the intervals overlap.

// Box [-h, h]: slab method. A zero direction component leaves that slab to the origin.
float BoxEntry(const Vec3f& q, const Vec3f& h, const Vec3f& d, const Vec3f& inv) {
  float t0 = 0, t1 = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0) {
      if (std::fabs(q[k]) > h[k]) return -1;
      continue;
    }
    float ta = (-h[k] - q[k]) * inv[k], tb = (h[k] - q[k]) * inv[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1 ? t0 : -1;
}

// The roots lo <= hi of a t^2 + 2 b t + c with a > 0 and b^2 - a c = s^2 >= 0, without
// cancellation (the smaller-magnitude root from the product of the roots, c / a).
void Roots(double a, double b, double c, double s, double* lo, double* hi) {
  const double m = b >= 0 ? -(b + s) : s - b;
  if (m == 0) {
    *lo = *hi = 0;
    return;
  }
  *lo = m / a, *hi = c / m;
  if (*lo > *hi) std::swap(*lo, *hi);
}

// Sphere of radius r (double: the quadratic loses digits in float near tangency).
float SphereEntry(const Vec3f& q, float r, const Vec3f& d) {
  const double a = double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z;
  const double b = double(q.x) * d.x + double(q.y) * d.y + double(q.z) * d.z;
  const double c = double(q.x) * q.x + double(q.y) * q.y + double(q.z) * q.z - double(r) * r;
  if (c <= 0) return 0;   // inside or on the surface
  if (b >= 0) return -1;  // outside and not heading in
  const double disc = b * b - a * c;
  if (disc < 0) return -1;
  double lo, hi;
  Roots(a, b, c, std::sqrt(disc), &lo, &hi);
  return static_cast<float>(lo);
}

// Finite cylinder along z: radius r, half height h; the caps are the slab |z| <= h.
float CylinderEntry(const Vec3f& q, float r, float h, const Vec3f& d) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  if (d.z == 0) {
    if (std::fabs(q.z) > h) return -1;
  } else {
    double ta = (-double(h) - q.z) / d.z, tb = (double(h) - q.z) / d.z;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return -1;
  }
  const double a = double(d.x) * d.x + double(d.y) * d.y;
  const double b = double(q.x) * d.x + double(q.y) * d.y;
  const double c = double(q.x) * q.x + double(q.y) * q.y - double(r) * r;
  if (a == 0) {  // parallel to the axis: inside the side for all t, or never
    if (c > 0) return -1;
  } else {
    const double disc = b * b - a * c;
    if (disc < 0) return -1;
    double lo, hi;
    Roots(a, b, c, std::sqrt(disc), &lo, &hi);
    t0 = std::max(t0, lo);
    t1 = std::min(t1, hi);
  }
  return t0 <= t1 ? static_cast<float>(t0) : -1;
}

Vec3f Inverse(const Vec3f& d) {
  const float inf = std::numeric_limits<float>::infinity();
  return {d.x != 0 ? 1 / d.x : inf, d.y != 0 ? 1 / d.y : inf, d.z != 0 ? 1 / d.z : inf};
}

// Collects obstacle indices from the broadphase, keeping only obstacles whose bounding box is
// within range of the origin (the cube query's corners reach farther than any ray).
class CandidateGather final : public btBroadphaseAabbCallback {
 public:
  CandidateGather(int group, std::span<const ShapeGeom> obstacles, const Vec3f& origin, float range,
                  std::vector<int>* out)
      : group_(group), obstacles_(obstacles), origin_(origin), range2_(range * range), out_(out) {}

  bool process(const btBroadphaseProxy* proxy) override {
    if ((proxy->m_collisionFilterGroup & group_) == 0) return true;
    const int i = static_cast<const btCollisionObject*>(proxy->m_clientObject)->getUserIndex2();
    if (i < 0 || i >= static_cast<int>(obstacles_.size())) return true;
    const ShapeGeom& g = obstacles_[i];
    const Vec3f h = HalfExtents(g);
    float d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const float e = std::fabs(origin_[k] - g.center[k]) - h[k];
      if (e > 0) d2 += e * e;
    }
    if (d2 < range2_) out_->push_back(i);
    return true;
  }

 private:
  int group_;
  std::span<const ShapeGeom> obstacles_;
  Vec3f origin_;
  float range2_;
  std::vector<int>* out_;
};

}  // namespace

float RayShapeDistance(const ShapeGeom& g, const Vec3f& origin, const Vec3f& dir) {
  const Vec3f q = origin - g.center;
  switch (g.shape) {
    case SPHERE:
      return SphereEntry(q, g.half.x, dir);
    case CYLINDER:
      return CylinderEntry(q, g.half.x, g.half.z, dir);
    case BOX:
    default:
      return BoxEntry(q, g.half, dir, Inverse(dir));
  }
}

TofSensors::TofSensors(std::span<const Vec3f> directions, float range)
    : dirs_(directions.begin(), directions.end()),
      best_(directions.size()),
      range_(range),
      safety_range_(range) {
  for (const Vec3f& d : dirs_) inv_.push_back(Inverse(d));
}

float TofSensors::Read(btBroadphaseInterface& broadphase, int obstacle_group,
                       std::span<const ShapeGeom> obstacles, const Vec3f& origin,
                       std::span<float> out) {
  candidates_.clear();
  if (dirs_.empty()) return 0;
  if (candidates_.capacity() < obstacles.size()) candidates_.reserve(obstacles.size());
  CandidateGather gather(obstacle_group, obstacles, origin, range_, &candidates_);
  const btVector3 lo(origin.x - range_, origin.y - range_, origin.z - range_);
  const btVector3 hi(origin.x + range_, origin.y + range_, origin.z + range_);
  broadphase.aabbTest(lo, hi, gather);
  return ReadAmong(obstacles, candidates_, origin, out);
}

float TofSensors::ReadAmong(std::span<const ShapeGeom> obstacles, std::span<const int> candidates,
                            const Vec3f& origin, std::span<float> out) {
  const int count = static_cast<int>(dirs_.size());
  std::fill(best_.begin(), best_.end(), range_);
  auto keep = [this](int j, float t) {
    if (t >= 0 && t < best_[j]) best_[j] = t;
  };
  for (const int i : candidates) {
    const ShapeGeom& g = obstacles[i];
    const Vec3f q = origin - g.center;
    switch (g.shape) {
      case SPHERE:
        for (int j = 0; j < count; ++j) keep(j, SphereEntry(q, g.half.x, dirs_[j]));
        break;
      case CYLINDER:
        for (int j = 0; j < count; ++j) keep(j, CylinderEntry(q, g.half.x, g.half.z, dirs_[j]));
        break;
      case BOX:
      default:
        for (int j = 0; j < count; ++j) keep(j, BoxEntry(q, g.half, dirs_[j], inv_[j]));
        break;
    }
  }
  float obstacles_sum = 0;
  for (int j = 0; j < count; ++j) obstacles_sum += TofReading(best_[j], safety_range_);
  if (arena_ > 0) {
    // From inside the cube, each ray leaves it through the nearest of the planes ahead.
    for (int j = 0; j < count; ++j) {
      float t = range_;
      for (int k = 0; k < 3; ++k) {
        const float d = dirs_[j][k];
        if (d > 0) t = std::min(t, (arena_ - origin[k]) * inv_[j][k]);
        if (d < 0) t = std::min(t, -origin[k] * inv_[j][k]);
      }
      keep(j, std::max(t, 0.0f));
    }
  }
  for (int j = 0; j < count; ++j) out[j] = TofReading(best_[j], range_);  // Eq. 3
  return obstacles_sum;
}

}  // namespace swarm
