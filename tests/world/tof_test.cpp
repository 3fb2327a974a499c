// Tests for world/tof.h: exact ray-shape distances on hand-placed boxes, spheres and
// cylinders; the J readings of TofSensors and of World against a ray-marching reference
// written here from DistanceToShape alone; moving obstacles; no allocation; and how Bullet's
// rayTest (the reference world_bench times) differs from the exact readings.
#include "world/tof.h"

#include <btBulletCollisionCommon.h>
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <vector>

#include "common/rng.h"
#include "tests/sanitizers.h"
#include "world/geometry.h"
#include "world/scenario.h"
#include "world/sensing.h"
#include "world/world.h"

namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace

#if !SWARM_SANITIZER_MALLOC
// Counts every allocation: libstdc++'s operator new and Bullet's btAlignedAlloc both call
// malloc. (A sanitizer's runtime owns malloc: nothing is counted there.)
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* malloc(std::size_t size) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1);
  return __libc_malloc(size);
}
#endif

namespace swarm {
namespace {

constexpr float kRange = 7;
constexpr int kObstacleGroup = 1 << 7;

ShapeGeom Box(Vec3f center, Vec3f size) { return MakeShape(BOX, center, size); }
ShapeGeom Sphere(Vec3f center, float diameter) {
  return MakeShape(SPHERE, center, {diameter, diameter, diameter});
}
ShapeGeom Cylinder(Vec3f center, float diameter, float height) {
  return MakeShape(CYLINDER, center, {diameter, diameter, height});
}

Vec3f Unit(Vec3f v) { return Normalized(v); }

Vec3f RandomUnit(Rng& rng) {
  return Unit({static_cast<float>(rng.Normal()), static_cast<float>(rng.Normal()),
               static_cast<float>(rng.Normal())});
}

bool Inside(std::span<const ShapeGeom> shapes, const Vec3f& p) {
  for (const ShapeGeom& g : shapes)
    if (DistanceToShape(g, p) == 0) return true;
  return false;
}

// Reference: march along the ray by the distance to the nearest surface (never less than
// 1e-4, so that grazing rays end), and bisect the step that first lands inside a shape down
// to 1e-7. Uses only DistanceToShape, in a frame centred on the ray's origin (float
// coordinates near 100 would cost 1e-5 of precision, 1e-4 along a grazing ray). -1 when
// nothing is hit before `range`.
float MarchDistance(std::span<const ShapeGeom> world_shapes, const Vec3f& o, const Vec3f& d,
                    float range) {
  std::vector<ShapeGeom> shapes(world_shapes.begin(), world_shapes.end());
  for (ShapeGeom& g : shapes) g.center -= o;
  auto at = [&](double t) { return d * static_cast<float>(t); };
  if (Inside(shapes, at(0))) return 0;
  double t = 0;
  while (t < range) {
    float clearance = std::numeric_limits<float>::infinity();
    for (const ShapeGeom& g : shapes) clearance = std::min(clearance, DistanceToShape(g, at(t)));
    const double next = t + std::max(1e-4, 0.9 * clearance);
    if (Inside(shapes, at(next))) {
      double lo = t, hi = next;
      while (hi - lo > 1e-7) {
        const double mid = 0.5 * (lo + hi);
        (Inside(shapes, at(mid)) ? hi : lo) = mid;
      }
      return hi < range ? static_cast<float>(hi) : -1;
    }
    t = next;
  }
  return -1;
}

// The reading the reference gives: Eq. 3 of the marched distance.
float ReferenceReading(std::span<const ShapeGeom> shapes, const Vec3f& o, const Vec3f& d,
                       float range) {
  return TofReading(MarchDistance(shapes, o, d, range), range);
}

// ---------------------------------------------------------------------------------------
// Single shapes.

TEST(TofRayShapeTest, BoxFacesEdgesAndInside) {
  const ShapeGeom box = Box({0, 0, 0}, {2, 4, 6});  // x in [-1, 1], y in [-2, 2], z in [-3, 3]
  EXPECT_FLOAT_EQ(RayShapeDistance(box, {-5, 0, 0}, {1, 0, 0}), 4);
  EXPECT_FLOAT_EQ(RayShapeDistance(box, {0, 7, 1}, {0, -1, 0}), 5);
  EXPECT_FLOAT_EQ(RayShapeDistance(box, {0.5f, 1, -9}, {0, 0, 1}), 6);
  EXPECT_EQ(RayShapeDistance(box, {-5, 0, 0}, {-1, 0, 0}), -1);  // pointing away
  // Axis-parallel rays 0.05 beside a face miss; 0.05 inside it they hit.
  EXPECT_EQ(RayShapeDistance(box, {-5, 2.05f, 0}, {1, 0, 0}), -1);
  EXPECT_FLOAT_EQ(RayShapeDistance(box, {-5, 1.95f, 0}, {1, 0, 0}), 4);
  EXPECT_EQ(RayShapeDistance(box, {-5, 0, 3.05f}, {1, 0, 0}), -1);
  // A ray across the z edge at x = -1, y = 2 (at 45 degrees to both faces) passing 0.05
  // outside it misses; 0.05 inside it, it enters the face x = -1 at 2.95.
  const Vec3f d = Unit({1, 1, 0}), out = Unit({-1, 1, 0}), edge{-1, 2, 0.5f};
  EXPECT_EQ(RayShapeDistance(box, edge + out * 0.05f - d * 3.0f, d), -1);
  EXPECT_NEAR(RayShapeDistance(box, edge - out * 0.05f - d * 3.0f, d), 2.95f, 1e-5f);
  // Past the corner (-1, 2, 3) downwards, 0.05 from it: outside (x - y < -3) it misses;
  // inside, it comes down on the top face z = 3 at 3.
  const Vec3f d3 = Unit({1, 1, -1}), corner{-1, 2, 3}, off = Unit({-1, 1, 0});
  EXPECT_EQ(RayShapeDistance(box, corner + off * 0.05f - d3 * 3.0f, d3), -1);
  EXPECT_NEAR(RayShapeDistance(box, corner - off * 0.05f - d3 * 3.0f, d3), 3, 1e-5f);
  // From inside, or on the surface, the ray meets the box at 0 (reading 1: contact).
  EXPECT_EQ(RayShapeDistance(box, {0, 0, 0}, {1, 0, 0}), 0);
  EXPECT_EQ(RayShapeDistance(box, {0.9f, 1.9f, 2.9f}, Unit({1, 1, 1})), 0);
  EXPECT_EQ(RayShapeDistance(box, {1, 0, 0}, {1, 0, 0}), 0);
  // An offset centre.
  EXPECT_FLOAT_EQ(RayShapeDistance(Box({50, 60, 70}, {2, 2, 2}), {50, 60, 60}, {0, 0, 1}), 9);
}

TEST(TofRayShapeTest, SphereHitsTangentsAndInside) {
  const ShapeGeom s = Sphere({10, 10, 10}, 4);  // radius 2
  EXPECT_FLOAT_EQ(RayShapeDistance(s, {5, 10, 10}, {1, 0, 0}), 3);
  EXPECT_EQ(RayShapeDistance(s, {5, 10, 10}, {-1, 0, 0}), -1);
  EXPECT_EQ(RayShapeDistance(s, {5, 12.05f, 10}, {1, 0, 0}), -1);  // 0.05 outside
  EXPECT_NEAR(RayShapeDistance(s, {5, 11.95f, 10}, {1, 0, 0}), 5 - std::sqrt(4 - 1.95 * 1.95),
              1e-5);
  const Vec3f d = Unit({1, 1, 1});
  EXPECT_NEAR(RayShapeDistance(s, Vec3f{10, 10, 10} - d * 6.0f, d), 4, 1e-5f);
  EXPECT_EQ(RayShapeDistance(s, {10.5f, 10, 10}, {0, 1, 0}), 0);  // inside
  EXPECT_EQ(RayShapeDistance(s, {12, 10, 10}, {1, 0, 0}), 0);     // on the surface
}

TEST(TofRayShapeTest, CylinderSidesAndCaps) {
  const ShapeGeom c = Cylinder({0, 0, 0}, 2, 4);  // radius 1, z in [-2, 2]
  // Side hits.
  EXPECT_FLOAT_EQ(RayShapeDistance(c, {-5, 0, 0}, {1, 0, 0}), 4);
  EXPECT_NEAR(RayShapeDistance(c, {-5, 0.6f, 1.9f}, {1, 0, 0}), 5 - 0.8f, 1e-5f);
  EXPECT_EQ(RayShapeDistance(c, {-5, 1.05f, 0}, {1, 0, 0}), -1);  // beside the side
  EXPECT_EQ(RayShapeDistance(c, {-5, 0, 2.05f}, {1, 0, 0}), -1);  // over the top cap
  EXPECT_FLOAT_EQ(RayShapeDistance(c, {-5, 0, 1.95f}, {1, 0, 0}), 4);
  // An oblique ray that comes down on the side just under the rim: x = -1 at z = 1.5.
  EXPECT_NEAR(RayShapeDistance(c, {-5, 0, 2.5f}, Unit({4, 0, -1})), std::sqrt(17.0f), 1e-5f);
  // Cap hits: straight down, oblique, and from below.
  EXPECT_FLOAT_EQ(RayShapeDistance(c, {0.5f, 0, 6}, {0, 0, -1}), 4);
  EXPECT_NEAR(RayShapeDistance(c, {0, 0, 5}, Unit({0.1f, 0, -1})), 3 * std::sqrt(1.01f), 1e-5f);
  EXPECT_FLOAT_EQ(RayShapeDistance(c, {0, -0.9f, -5}, {0, 0, 1}), 3);
  // Parallel to the axis: 0.05 outside the radius misses, 0.05 inside hits the cap.
  EXPECT_EQ(RayShapeDistance(c, {1.05f, 0, 5}, {0, 0, -1}), -1);
  EXPECT_FLOAT_EQ(RayShapeDistance(c, {0.95f, 0, 5}, {0, 0, -1}), 3);
  // Past the rim at (-1, 0, 2), upwards in the x-z plane: 0.05 outside it misses; 0.05 inside
  // it the ray enters the side (x = -1) at 2.95.
  const Vec3f d = Unit({1, 0, 1}), out = Unit({-1, 0, 1}), rim{-1, 0, 2};
  EXPECT_EQ(RayShapeDistance(c, rim + out * 0.05f - d * 3.0f, d), -1);
  EXPECT_NEAR(RayShapeDistance(c, rim - out * 0.05f - d * 3.0f, d), 2.95f, 1e-5f);
  // Round, not square: a ray past the box corner (1, 1) at 45 degrees misses.
  EXPECT_EQ(RayShapeDistance(c, {0.8f, 0.8f, -5}, {0, 0, 1}), -1);
  // Inside.
  EXPECT_EQ(RayShapeDistance(c, {0.2f, 0.3f, 1.5f}, {0, 0, 1}), 0);
}

TEST(TofRayShapeTest, MatchesRayMarchingForEachShape) {
  Rng rng(5);
  int hits = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3f center{static_cast<float>(rng.Uniform(20, 80)),
                       static_cast<float>(rng.Uniform(20, 80)),
                       static_cast<float>(rng.Uniform(20, 80))};
    const Vec3f size{static_cast<float>(rng.Uniform(1, 10)), static_cast<float>(rng.Uniform(1, 10)),
                     static_cast<float>(rng.Uniform(1, 10))};
    const ShapeGeom g = MakeShape(static_cast<Shape>(i % 3 == 0   ? BOX
                                                     : i % 3 == 1 ? SPHERE
                                                                  : CYLINDER),
                                  center, size);
    const Vec3f o = center + RandomUnit(rng) * static_cast<float>(rng.Uniform(0, 12));
    // Aim near the shape so that about half the rays hit.
    const Vec3f aim = center + Vec3f{static_cast<float>(rng.Uniform(-1, 1)) * g.half.x,
                                     static_cast<float>(rng.Uniform(-1, 1)) * g.half.y,
                                     static_cast<float>(rng.Uniform(-1, 1)) * g.half.z} *
                                   1.3f;
    const Vec3f d = Unit(aim - o);
    const float t = RayShapeDistance(g, o, d);
    const float ref = MarchDistance({&g, 1}, o, d, 30);
    hits += ref >= 0;
    ASSERT_EQ(t >= 0, ref >= 0) << "shape " << i << " t " << t << " reference " << ref;
    if (ref >= 0) {
      ASSERT_NEAR(t, ref, 1e-4f) << "shape " << i;
    }
  }
  EXPECT_GT(hits, 1000);
  EXPECT_LT(hits, 2500);
}

// ---------------------------------------------------------------------------------------
// TofSensors: the nearest hit among candidates, Eq. 3, the broadphase query.

std::vector<int> All(size_t n) {
  std::vector<int> all(n);
  for (size_t i = 0; i < n; ++i) all[i] = static_cast<int>(i);
  return all;
}

TEST(TofSensorsTest, NearestOfSeveralWithinRange) {
  const std::vector<Vec3f> dirs = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, -1}};
  TofSensors tof(dirs, kRange);
  const std::vector<ShapeGeom> shapes = {
      Box({15, 10, 10}, {2, 2, 2}),       // +x: face at 14, behind the sphere
      Sphere({13, 10, 10}, 2),            // +x: surface at 12 (nearest)
      Cylinder({4, 10, 10}, 2, 2),        // -x: side at 5
      Box({10, 18, 10}, {2, 2, 2}),       // +y: face at 17 = exactly the range: 0
      Sphere({10, 10, 17.5f}, 1),         // +z: surface at 17 = the range: 0
      Cylinder({10, 10, 3.5f}, 1, 2.8f),  // -z: cap at 4.9, 5.1 away
  };
  std::vector<float> out(dirs.size(), -1);
  tof.ReadAmong(shapes, All(shapes.size()), {10, 10, 10}, out);
  EXPECT_FLOAT_EQ(out[0], TofReading(2, kRange));
  EXPECT_FLOAT_EQ(out[1], TofReading(5, kRange));
  EXPECT_EQ(out[2], 0);
  EXPECT_EQ(out[3], 0);
  EXPECT_NEAR(out[4], TofReading(5.1f, kRange), 1e-6f);
  // Without the sphere, +x sees the box.
  const std::vector<int> some = {0, 2, 3, 4, 5};
  tof.ReadAmong(shapes, some, {10, 10, 10}, out);
  EXPECT_FLOAT_EQ(out[0], TofReading(4, kRange));
  // No candidates: all zero.
  tof.ReadAmong(shapes, {}, {10, 10, 10}, out);
  for (float r : out) EXPECT_EQ(r, 0);
  // Inside the box: every ray reads contact.
  tof.ReadAmong(shapes, All(shapes.size()), {15, 10.5f, 10}, out);
  for (float r : out) EXPECT_EQ(r, 1);
}

// The arena's walls end the rays that reach them; the returned sum (R_s's, Eq. 7) counts the
// obstacles only, each read against the safety range.
TEST(TofSensorsTest, ArenaWallsAreSeenAndTheSumCountsObstaclesWithinTheSafetyRange) {
  const std::vector<Vec3f> dirs = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
  TofSensors tof(dirs, kRange);
  const std::vector<ShapeGeom> shapes = {Sphere({13, 10, 10}, 2)};  // +x: surface at 12
  std::vector<float> out(dirs.size(), -1);
  // Without walls: only the sphere, 2 away.
  EXPECT_FLOAT_EQ(tof.ReadAmong(shapes, All(1), {10, 10, 10}, out), TofReading(2, kRange));
  EXPECT_EQ(out[1], 0);
  // In a 14-unit arena: -x meets the wall x = 0 at 10 (out of range: 0), +y the wall y = 14 at
  // 4, -y y = 0 at 10 (0); +x still the sphere, nearer than the wall x = 14.
  tof.SenseArena(14);
  EXPECT_FLOAT_EQ(tof.ReadAmong(shapes, All(1), {10, 10, 10}, out), TofReading(2, kRange));
  EXPECT_FLOAT_EQ(out[0], TofReading(2, kRange));
  EXPECT_EQ(out[1], 0);
  EXPECT_FLOAT_EQ(out[2], TofReading(4, kRange));
  EXPECT_EQ(out[3], 0);
  // With no obstacle the walls are read and the sum is 0.
  EXPECT_EQ(tof.ReadAmong(shapes, {}, {10, 10, 10}, out), 0);
  EXPECT_FLOAT_EQ(out[0], TofReading(4, kRange));
  // A safety range of 3 reads the sphere 2 away as 1 - 2/3 for the sum; the readings keep
  // the sensing range. One of 1.5 does not count it.
  tof.SetSafetyRange(3);
  EXPECT_FLOAT_EQ(tof.ReadAmong(shapes, All(1), {10, 10, 10}, out), TofReading(2, 3));
  EXPECT_FLOAT_EQ(out[0], TofReading(2, kRange));
  tof.SetSafetyRange(1.5f);
  EXPECT_EQ(tof.ReadAmong(shapes, All(1), {10, 10, 10}, out), 0);
}

// A Bullet collision world holding `shapes` as world.cpp builds them (btBoxShape,
// btSphereShape, btCylinderShapeZ), user index 2 the shape's index.
class BulletScene {
 public:
  explicit BulletScene(std::span<const ShapeGeom> shapes) {
    for (size_t i = 0; i < shapes.size(); ++i) {
      const ShapeGeom& g = shapes[i];
      const btVector3 half(g.half.x, g.half.y, g.half.z);
      if (g.shape == SPHERE)
        shapes_.push_back(std::make_unique<btSphereShape>(g.half.x));
      else if (g.shape == CYLINDER)
        shapes_.push_back(std::make_unique<btCylinderShapeZ>(half));
      else
        shapes_.push_back(std::make_unique<btBoxShape>(half));
      auto o = std::make_unique<btCollisionObject>();
      btTransform tr;
      tr.setIdentity();
      tr.setOrigin({g.center.x, g.center.y, g.center.z});
      o->setWorldTransform(tr);
      o->setCollisionShape(shapes_.back().get());
      o->setUserIndex2(static_cast<int>(i));
      world_.addCollisionObject(o.get(), kObstacleGroup, -1);
      objects_.push_back(std::move(o));
    }
    // As every stepSimulation does: broadphase AABBs grown by the contact breaking threshold
    // (0.02), so that rays passing that close to a box reach Bullet's narrow phase, as they do
    // in the world after its first step.
    world_.updateAabbs();
  }
  ~BulletScene() {
    for (auto& o : objects_) world_.removeCollisionObject(o.get());
  }
  BulletScene(const BulletScene&) = delete;
  BulletScene& operator=(const BulletScene&) = delete;

  btBroadphaseInterface& broadphase() { return broadphase_; }
  // Bullet's rayTest hit distance of origin + t dir, t in [0, range], or -1.
  // `object`, when given, gets the index of the shape hit.
  float RayTest(const Vec3f& o, const Vec3f& d, float range, int* object = nullptr) {
    const btVector3 from(o.x, o.y, o.z),
        to(o.x + d.x * range, o.y + d.y * range, o.z + d.z * range);
    btCollisionWorld::ClosestRayResultCallback hit(from, to);
    world_.rayTest(from, to, hit);
    if (object != nullptr) *object = hit.hasHit() ? hit.m_collisionObject->getUserIndex2() : -1;
    return hit.hasHit() ? hit.m_closestHitFraction * range : -1;
  }

 private:
  btDefaultCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_{&config_};
  btDbvtBroadphase broadphase_;
  btCollisionWorld world_{&dispatcher_, &broadphase_, &config_};
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<btCollisionObject>> objects_;
};

// Random boxes, spheres and cylinders in a 30-unit cube.
std::vector<ShapeGeom> RandomShapes(Rng& rng, int count) {
  std::vector<ShapeGeom> shapes;
  for (int i = 0; i < count; ++i) {
    const Vec3f c{static_cast<float>(rng.Uniform(0, 30)), static_cast<float>(rng.Uniform(0, 30)),
                  static_cast<float>(rng.Uniform(0, 30))};
    const Vec3f s{static_cast<float>(rng.Uniform(1, 6)), static_cast<float>(rng.Uniform(1, 6)),
                  static_cast<float>(rng.Uniform(1, 6))};
    shapes.push_back(MakeShape(static_cast<Shape>(rng.Below(3)), c, s));
  }
  return shapes;
}

Vec3f FreePoint(Rng& rng, std::span<const ShapeGeom> shapes, float lo, float hi) {
  for (;;) {
    const Vec3f p{static_cast<float>(rng.Uniform(lo, hi)), static_cast<float>(rng.Uniform(lo, hi)),
                  static_cast<float>(rng.Uniform(lo, hi))};
    bool free = true;
    for (const ShapeGeom& g : shapes) free = free && DistanceToShape(g, p) > 0.1f;
    if (free) return p;
  }
}

// Readings from the broadphase query equal those among all obstacles and the reference.
TEST(TofSensorsTest, BroadphaseReadingsMatchRayMarching) {
  Rng rng(7);
  const std::vector<ShapeGeom> shapes = RandomShapes(rng, 60);
  BulletScene scene(shapes);
  const std::vector<Vec3f> dirs = TofDirections(64);
  TofSensors tof(dirs, kRange);
  std::vector<float> read(dirs.size()), among(dirs.size());
  int hits = 0, candidates = 0;
  for (int q = 0; q < 150; ++q) {
    const Vec3f p = FreePoint(rng, shapes, -3, 33);
    tof.Read(scene.broadphase(), kObstacleGroup, shapes, p, read);
    candidates += static_cast<int>(tof.candidates().size());
    tof.ReadAmong(shapes, All(shapes.size()), p, among);
    for (size_t j = 0; j < dirs.size(); ++j) {
      ASSERT_EQ(read[j], among[j]) << "query " << q << " ray " << j;
      const float ref = ReferenceReading(shapes, p, dirs[j], kRange);
      ASSERT_NEAR(read[j], ref, 1e-4f) << "query " << q << " ray " << j;
      hits += ref > 0;
    }
  }
  EXPECT_GT(hits, 1000);                // the scene is dense enough to mean something
  EXPECT_LT(candidates, 150 * 60 / 3);  // and the query culls
}

TEST(TofSensorsTest, ReadDoesNotAllocate) {
#if SWARM_SANITIZER_MALLOC
  GTEST_SKIP() << "malloc is the sanitizer's";
#endif
  Rng rng(3);
  const std::vector<ShapeGeom> shapes = RandomShapes(rng, 100);
  BulletScene scene(shapes);
  TofSensors tof(TofDirections(18), kRange);
  std::vector<float> out(18);
  std::vector<Vec3f> points;
  for (int i = 0; i < 500; ++i) points.push_back(FreePoint(rng, shapes, 0, 30));
  tof.Read(scene.broadphase(), kObstacleGroup, shapes, points[0], out);  // grows the buffer
  allocations = 0;
  counting = true;
  for (const Vec3f& p : points) tof.Read(scene.broadphase(), kObstacleGroup, shapes, p, out);
  counting = false;
  EXPECT_EQ(allocations.load(), 0);
}

// ---------------------------------------------------------------------------------------
// World: placed obstacles, moving obstacles, Bullet's rayTest on a table1 scene.

void Set(swarm::Vec3* v, const Vec3f& p) {
  v->set_x(p.x);
  v->set_y(p.y);
  v->set_z(p.z);
}

Obstacle* Add(Scenario* s, Shape shape, Vec3f center, Vec3f size) {
  Obstacle* o = s->add_obstacles();
  o->set_shape(shape);
  Set(o->mutable_center(), center);
  Set(o->mutable_size(), size);
  return o;
}

Scenario SmallScenario(int agents) {
  Scenario s;
  s.set_name("tof");
  s.set_arena_size(40);
  s.set_distance(EUCLIDEAN);
  s.mutable_agents()->set_count(agents);
  s.mutable_targets()->set_count(1);
  Set(s.mutable_targets()->add_placed()->mutable_position(), {2, 2, 2});
  s.mutable_sensing()->set_tof_sensors(64);
  s.mutable_sensing()->set_sensor_range(kRange);
  s.mutable_sensing()->set_tof_sees_arena(false);  // the references know obstacles only
  return s;
}

TEST(TofWorldTest, PlacedObstaclesMatchReference) {
  Scenario s = SmallScenario(3);
  Add(&s, BOX, {20, 20, 20}, {4, 2, 6});
  Add(&s, SPHERE, {27, 20, 20}, {3, 3, 3});
  Add(&s, CYLINDER, {20, 27, 21}, {4, 4, 5});
  ValidateScenario(s, nullptr);
  World w(s, 1);
  // The reference's shapes straight from the scenario, not from the world.
  std::vector<ShapeGeom> shapes;
  for (const Obstacle& o : s.obstacles())
    shapes.push_back(MakeShape(o.shape(), ToVec(o.center()), ToVec(o.size())));
  const std::span<const Vec3f> dirs = w.tof_directions();
  const int j_count = static_cast<int>(dirs.size());
  Rng rng(9);
  int hits = 0;
  for (int q = 0; q < 40; ++q) {
    for (int a = 0; a < 3; ++a) w.SetAgentPosition(a, FreePoint(rng, shapes, 15, 30));
    w.Sense();
    for (int a = 0; a < 3; ++a)
      for (int j = 0; j < j_count; ++j) {
        const float ref = ReferenceReading(shapes, w.agent_positions()[a], dirs[j], kRange);
        hits += ref > 0;
        ASSERT_NEAR(w.tof()[a * j_count + j], ref, 1e-4f) << "query " << q << " agent " << a;
      }
  }
  EXPECT_GT(hits, 500);
}

// A box oscillating 12 units along x and a sphere along z; agents sit beside the far ends of
// their paths, where a broadphase AABB left at the start would not reach.
TEST(TofWorldTest, MovingObstaclesAreSeenWhereTheyAre) {
  Scenario s = SmallScenario(2);
  s.set_episode_steps(1000);
  Obstacle* box = Add(&s, BOX, {20, 20, 20}, {2, 2, 2});
  box->mutable_motion()->set_pattern(Motion::OSCILLATE);
  Set(box->mutable_motion()->mutable_axis(), {1, 0, 0});
  box->mutable_motion()->set_amplitude(12);
  box->mutable_motion()->set_period(4);
  Obstacle* ball = Add(&s, SPHERE, {10, 30, 20}, {2, 2, 2});
  ball->mutable_motion()->set_pattern(Motion::OSCILLATE);
  Set(ball->mutable_motion()->mutable_axis(), {0, 0, 1});
  ball->mutable_motion()->set_amplitude(10);
  ball->mutable_motion()->set_period(3);
  ValidateScenario(s, nullptr);
  World w(s, 1);
  const float dt = s.physics().time_step();
  // Where the motion says they are at step k (Motion::OSCILLATE), from the scenario alone.
  auto shapes_at = [&](int k) {
    const float t = k * dt;
    return std::vector<ShapeGeom>{Box({20 + 12 * std::sin(6.2831853f * t / 4), 20, 20}, {2, 2, 2}),
                                  Sphere({10, 30, 20 + 10 * std::sin(6.2831853f * t / 3)}, 2)};
  };
  const Vec3f near_box_end{33, 20, 23.5f}, near_ball_end{10, 33, 29.5f};
  auto place = [&] {
    w.SetAgentPosition(0, near_box_end);
    w.SetAgentPosition(1, near_ball_end);
  };
  const std::span<const Vec3f> dirs = w.tof_directions();
  const int j_count = static_cast<int>(dirs.size());
  auto check = [&](int k, const char* when) {
    const std::vector<ShapeGeom> shapes = shapes_at(k);
    int hits = 0;
    for (int a = 0; a < 2; ++a)
      for (int j = 0; j < j_count; ++j) {
        const float ref = ReferenceReading(shapes, w.agent_positions()[a], dirs[j], kRange);
        hits += ref > 0;
        EXPECT_NEAR(w.tof()[a * j_count + j], ref, 1e-4f)
            << when << " step " << k << " agent " << a << " ray " << j;
      }
    return hits;
  };
  place();
  w.Sense();
  EXPECT_EQ(check(0, "after Reset + Sense"), 0);  // both far from their agents at the start
  const std::vector<float> zero(3 * 2, 0.0f);
  std::vector<float> obs(2 * w.obs_size()), rewards(2);
  int steps_with_hits = 0;
  for (int k = 1; k <= 200; ++k) {
    w.Step(zero, obs, rewards);
    ASSERT_EQ(w.step(), k);
    steps_with_hits += check(k, "after Step") > 0;
    if (k % 25 == 0) {  // hand-placed again, sensed without a step
      place();
      w.Sense();
      check(k, "after Sense");
    }
  }
  // The box passes its agent every 4 s (200 steps), the ball every 3 s (150 steps).
  EXPECT_GT(steps_with_hits, 20);
  EXPECT_LT(steps_with_hits, 180);
  w.Reset();
  place();
  w.Sense();
  EXPECT_EQ(check(0, "after a second Reset"), 0);
}

// How close the segment o + t d, t in [0, range], comes to the shape g (0 if it meets it):
// the distance to a convex shape is convex along a line, so a ternary search finds it.
float ClosestApproach(const ShapeGeom& g, const Vec3f& o, const Vec3f& d, float range) {
  double lo = 0, hi = range;
  auto at = [&](double t) { return DistanceToShape(g, o + d * static_cast<float>(t)); };
  for (int i = 0; i < 200; ++i) {
    const double a = lo + (hi - lo) / 3, b = hi - (hi - lo) / 3;
    if (at(a) <= at(b))
      hi = b;
    else
      lo = a;
  }
  return at(0.5 * (lo + hi));
}

// Bullet's rayTest (the reference world_bench times) against the exact readings on
// table1_arena100's scenes, with agents placed next to obstacles. Where they disagree the
// exact reading must be the reference's, and Bullet's answer a grazing one: a hit on an
// obstacle that the ray passes close by (where the exact ray hits nothing, or hits something
// farther), a hit too early on an obstacle the ray meets at a shallow angle, or no hit where
// the ray clips an obstacle.
TEST(TofWorldTest, BulletRayTestDisagreesOnlyOnGrazingRays) {
  Scenario s = LoadScenario(SWARM_SOURCE_DIR "/scenarios/table1_arena100.pbtxt");
  s.mutable_sensing()->set_tof_sees_arena(false);  // obstacles only: Bullet knows no walls
  World w(s, 2);
  const int n = w.num_agents();
  const std::span<const Vec3f> dirs = w.tof_directions();
  const int j_count = static_cast<int>(dirs.size());
  const float range = s.sensing().sensor_range();
  Rng rng(21);
  int64_t rays = 0, hits = 0, false_hits = 0, passed = 0, early = 0, missed = 0, late = 0;
  float max_miss_distance = 0, max_early = 0, max_chord = 0;
  for (int episode = 0; episode < 10; ++episode) {
    if (episode > 0) w.Reset();  // new random obstacles
    std::vector<ShapeGeom> shapes;
    for (const World::ObstacleView& o : w.obstacles()) shapes.push_back(o.geom);
    BulletScene scene(shapes);
    for (int q = 0; q < 40; ++q) {
      for (int a = 0; a < n; ++a) {
        // Near a random obstacle, so that many rays hit and many graze.
        const ShapeGeom& g = shapes[rng.Below(shapes.size())];
        const Vec3f r = g.half + Vec3f{4, 4, 4};
        Vec3f p;
        do {
          p = g.center + Vec3f{static_cast<float>(rng.Uniform(-r.x, r.x)),
                               static_cast<float>(rng.Uniform(-r.y, r.y)),
                               static_cast<float>(rng.Uniform(-r.z, r.z))};
        } while (std::any_of(shapes.begin(), shapes.end(),
                             [&](const ShapeGeom& o) { return DistanceToShape(o, p) < 0.3f; }));
        w.SetAgentPosition(a, p);
      }
      w.Sense();
      for (int a = 0; a < n; ++a) {
        const Vec3f p = w.agent_positions()[a];
        for (int j = 0; j < j_count; ++j, ++rays) {
          const float reading = w.tof()[a * j_count + j];
          const float exact = reading > 0 ? (1 - reading) * range : -1;
          int object = -1;
          const float bullet = scene.RayTest(p, dirs[j], range, &object);
          hits += exact >= 0;
          const bool agree = (exact < 0 && bullet < 0) ||
                             (exact >= 0 && bullet >= 0 && std::fabs(bullet - exact) <= 1e-3f);
          if (agree) {
            if (rays % 97 == 0) {
              ASSERT_NEAR(reading, ReferenceReading(shapes, p, dirs[j], range), 1e-4f);
            }
            continue;
          }
          ASSERT_NEAR(reading, ReferenceReading(shapes, p, dirs[j], range), 1e-4f)
              << "ray " << j << " of agent at " << p.x << "," << p.y << "," << p.z;
          if (bullet < 0) {  // how far the ray runs inside the obstacle Bullet missed
            float chord = 0;
            while (chord < 1 && Inside(shapes, p + dirs[j] * (exact + chord + 1e-4f)))
              chord += 1e-3f;
            max_chord = std::max(max_chord, chord);
            ++missed;
          } else if (exact >= 0 && bullet > exact) {
            ++late;
          } else if (const float t = RayShapeDistance(shapes[object], p, dirs[j]);
                     t >= 0 && t < range) {
            max_early = std::max(max_early, t - bullet);  // on the obstacle the ray enters
            ++early;
          } else {  // on an obstacle the ray misses: how close does it pass?
            max_miss_distance =
                std::max(max_miss_distance, ClosestApproach(shapes[object], p, dirs[j], range));
            ++(exact < 0 ? false_hits : passed);
          }
        }
      }
    }
  }
  const int64_t disagreements = false_hits + passed + early + missed + late;
  spdlog::info(
      "Bullet rayTest vs exact ToF on table1_arena100 scenes, agents next to obstacles: {} "
      "rays, {} hits; {} disagree by more than 1e-3: {} hits on an obstacle the ray misses "
      "({} where the exact ray hits nothing, {} in front of its hit; the ray passes at most "
      "{:.3f} from it), {} hits up to {:.3f} early on the obstacle entered (shallow incidence), "
      "{} missed hits (at most {:.3f} of ray inside), {} late hits",
      rays, hits, disagreements, false_hits + passed, false_hits, passed, max_miss_distance, early,
      max_early, missed, max_chord, late);
  RecordProperty("rays", static_cast<int>(rays));
  RecordProperty("false_hits", static_cast<int>(false_hits + passed));
  RecordProperty("early_hits", static_cast<int>(early));
  RecordProperty("missed_hits", static_cast<int>(missed));
  EXPECT_GT(hits, rays / 20);
  EXPECT_LT(disagreements, rays / 50);
  EXPECT_LT(max_miss_distance, 0.1f);  // Bullet's false hits are grazing ones
  EXPECT_LT(max_chord, 0.1f);          // and so are its misses
  EXPECT_EQ(late, 0);
}

}  // namespace
}  // namespace swarm
