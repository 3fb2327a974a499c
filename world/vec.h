// The small 3-vector the world computes with. Bullet's btVector3 stays inside world.cpp.
#pragma once

#include <algorithm>
#include <cmath>

namespace swarm {

struct Vec3f {
  float x = 0, y = 0, z = 0;

  Vec3f operator+(const Vec3f& o) const { return {x + o.x, y + o.y, z + o.z}; }
  Vec3f operator-(const Vec3f& o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vec3f operator*(float s) const { return {x * s, y * s, z * s}; }
  Vec3f& operator+=(const Vec3f& o) {
    x += o.x, y += o.y, z += o.z;
    return *this;
  }
  Vec3f& operator-=(const Vec3f& o) {
    x -= o.x, y -= o.y, z -= o.z;
    return *this;
  }
  float operator[](int k) const { return k == 0 ? x : (k == 1 ? y : z); }
  float& operator[](int k) { return k == 0 ? x : (k == 1 ? y : z); }
  bool operator==(const Vec3f&) const = default;
};

inline float Dot(const Vec3f& a, const Vec3f& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline float Norm(const Vec3f& a) { return std::sqrt(Dot(a, a)); }
inline float Distance(const Vec3f& a, const Vec3f& b) { return Norm(a - b); }
// a / |a|, or zero when a is (almost) zero.
inline Vec3f Normalized(const Vec3f& a) {
  const float n = Norm(a);
  return n > 1e-6f ? a * (1.0f / n) : Vec3f{};
}

}  // namespace swarm
