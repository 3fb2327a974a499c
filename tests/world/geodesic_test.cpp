// Tests for world/geodesic.h: the voxel grid (occupancy, inflation, line of sight) and the
// lazy Dijkstra distance field, checked against an independent priority-queue Dijkstra.
#include "world/geodesic.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <queue>
#include <utility>
#include <vector>

#include "common/rng.h"
#include "world/geometry.h"

namespace swarm {
namespace {

constexpr uint32_t kUnreached = GeodesicField::kUnreached;

// Padded index of interior voxel (x, y, z), 0-based, in the documented (n+2)^3 layout.
int Index(const VoxelGrid& g, int x, int y, int z) {
  return (z + 1) * g.stride_z() + (y + 1) * g.stride_y() + (x + 1);
}

// Reference: textbook Dijkstra with a binary heap over the 26-neighbourhood, weights
// 10 / 14 / 17 for 1 / 2 / 3 changed axes. Blocked voxels are never entered.
std::vector<uint32_t> ReferenceDistances(const VoxelGrid& g, int source) {
  const int m = g.n() + 2;
  std::vector<uint32_t> dist(g.size(), kUnreached);
  using Item = std::pair<uint32_t, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  dist[source] = 0;
  queue.push({0, source});
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d != dist[v]) continue;
    const int x = v % m, y = (v / m) % m, z = v / (m * m);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int axes = (dx != 0) + (dy != 0) + (dz != 0);
          if (axes == 0) continue;
          const int wx = x + dx, wy = y + dy, wz = z + dz;
          if (wx < 0 || wy < 0 || wz < 0 || wx >= m || wy >= m || wz >= m) continue;
          const int w = (wz * m + wy) * m + wx;
          if (g.blocked(w)) continue;
          const uint32_t nd = d + (axes == 1 ? 10u : axes == 2 ? 14u : 17u);
          if (nd < dist[w]) {
            dist[w] = nd;
            queue.push({nd, w});
          }
        }
  }
  return dist;
}

// Blocks the shell of voxels x, y, z in [lo, lo + 3] (a 4^3 cube) so that the 2^3 voxels
// [lo + 1, lo + 2]^3 inside are enclosed. Each face is a slab half a voxel thick around
// one layer of voxel centres.
void BlockHollowCube(VoxelGrid* g, int lo) {
  const float v = g->voxel();
  const float mid = (lo + 2.0f) * v;  // centre of the 4-voxel cube
  for (int axis = 0; axis < 3; ++axis)
    for (const int layer : {lo, lo + 3}) {
      Vec3f center{mid, mid, mid}, size{4 * v, 4 * v, 4 * v};
      center[axis] = (layer + 0.5f) * v;
      size[axis] = 0.5f * v;
      g->Block(MakeShape(BOX, center, size), 0);
    }
}

// A grid of n^3 voxels of edge `voxel` with `boxes` random boxes and an enclosed cavity.
VoxelGrid RandomGrid(int n, float voxel, int boxes, Rng* rng) {
  VoxelGrid g(n * voxel, voxel);
  for (int i = 0; i < boxes; ++i) {
    const Vec3f c{static_cast<float>(rng->Uniform(0, n * voxel)),
                  static_cast<float>(rng->Uniform(0, n * voxel)),
                  static_cast<float>(rng->Uniform(0, n * voxel))};
    const Vec3f s{static_cast<float>(rng->Uniform(0.5, n * voxel / 3)),
                  static_cast<float>(rng->Uniform(0.5, n * voxel / 3)),
                  static_cast<float>(rng->Uniform(0.5, n * voxel / 3))};
    g.Block(MakeShape(BOX, c, s), static_cast<float>(rng->Uniform(0, 0.5 * voxel)));
  }
  BlockHollowCube(&g, 1);  // cavity voxels [2, 3]^3
  return g;
}

bool InCavity(int x, int y, int z) {
  return x >= 2 && x <= 3 && y >= 2 && y <= 3 && z >= 2 && z <= 3;
}

// A random free voxel outside the cavity.
int RandomFreeVoxel(const VoxelGrid& g, Rng* rng) {
  for (;;) {
    const int x = static_cast<int>(rng->Below(g.n())), y = static_cast<int>(rng->Below(g.n())),
              z = static_cast<int>(rng->Below(g.n()));
    const int v = Index(g, x, y, z);
    if (!g.blocked(v) && !InCavity(x, y, z)) return v;
  }
}

// (a) Complete() settles every voxel to the reference distance, voxel for voxel.
TEST(GeodesicFieldTest, CompleteMatchesReferenceDijkstraOnRandomGrids) {
  Rng rng(20240611);
  int grids = 0, reached = 0, unreached = 0, cavity_free = 0;
  for (const int n : {8, 9, 10, 11, 12}) {
    for (const float voxel : {1.0f, 0.5f}) {
      VoxelGrid g = RandomGrid(n, voxel, 3 + n / 3, &rng);
      GeodesicField field;  // reused across sources: the touched-voxel reset path
      for (int source_try = 0; source_try < 3; ++source_try) {
        const int source = RandomFreeVoxel(g, &rng);
        field.Start(g, g.CenterOf(source));
        ASSERT_EQ(field.source_index(), source);
        field.Complete();
        const std::vector<uint32_t> ref = ReferenceDistances(g, source);
        for (int z = 0; z < n; ++z)
          for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
              const int v = Index(g, x, y, z);
              if (g.blocked(v)) continue;
              ASSERT_EQ(field.raw(v), ref[v])
                  << "n=" << n << " voxel=" << voxel << " at (" << x << "," << y << "," << z << ")";
              ++(ref[v] == kUnreached ? unreached : reached);
              // The cavity's free voxels are enclosed by the shell.
              if (InCavity(x, y, z)) {
                EXPECT_EQ(field.raw(v), kUnreached);
                ++cavity_free;
              }
            }
      }
      ++grids;
    }
  }
  EXPECT_EQ(grids, 10);
  // The comparison covered both reachable and unreachable voxels, the cavity among them.
  EXPECT_GT(reached, 10 * 3 * 8 * 8 * 8 / 2);
  EXPECT_GE(unreached, cavity_free);
  EXPECT_GT(cavity_free, 8);
}

// A field restarted after the grid changed must not keep distances from the old grid.
TEST(GeodesicFieldTest, RestartAfterBlockMatchesReference) {
  VoxelGrid g(10, 1);
  GeodesicField field;
  const Vec3f source{1.5f, 1.5f, 1.5f};
  field.Start(g, source);
  field.Complete();
  // A slab through the middle: x voxel 5, all y, z except y in [8, 9].
  g.Block(MakeShape(BOX, {5.5f, 4.0f, 5.0f}, {0.5f, 8.0f, 10.0f}), 0);
  field.Start(g, source);
  field.Complete();
  const std::vector<uint32_t> ref = ReferenceDistances(g, g.IndexOf(source));
  for (int v = 0; v < g.size(); ++v)
    if (!g.blocked(v)) {
      ASSERT_EQ(field.raw(v), ref[v]) << "voxel " << v;
    }
  // Voxel (9, 1, 1) is reached only round the slab's end, so it is farther than the open
  // straight run of 8 voxels (raw 80).
  EXPECT_GT(field.raw(Index(g, 9, 1, 1)), 80u);
}

// The same field object restarted on a grid that was replaced (assigned a new grid of the
// same size, built with as many Block() calls, so at the same address with the same
// version) must not keep the old grid's distances.
TEST(GeodesicFieldTest, RestartOnReplacedGridMatchesReference) {
  VoxelGrid g(10, 1);
  g.Block(MakeShape(BOX, {2.5f, 5.0f, 5.0f}, {0.5f, 10.0f, 10.0f}), 0);  // plane x voxel 2
  GeodesicField field;
  const Vec3f source{7.5f, 7.5f, 7.5f};
  field.Start(g, source);
  field.Complete();
  // Voxel (1, 5, 5) lies behind the full plane: unreachable.
  ASSERT_EQ(field.raw(Index(g, 1, 5, 5)), kUnreached);

  g = VoxelGrid(10, 1);
  g.Block(MakeShape(BOX, {5.5f, 5.0f, 5.0f}, {0.5f, 10.0f, 10.0f}), 0);  // plane x voxel 5
  field.Start(g, source);
  field.Complete();
  const std::vector<uint32_t> ref = ReferenceDistances(g, g.IndexOf(source));
  int mismatches = 0;
  for (int v = 0; v < g.size(); ++v)
    if (!g.blocked(v)) mismatches += field.raw(v) != ref[v];
  EXPECT_EQ(mismatches, 0);
  // Voxel (2, 7, 7) is now free; from (7, 7, 7) it is behind the plane at x voxel 5:
  // unreachable in the new grid.
  EXPECT_EQ(field.raw(Index(g, 2, 7, 7)), kUnreached);
  EXPECT_LT(field.DistanceAt({2.5f, 7.5f, 7.5f}), 0.0f);
}

// (b) A lazy field answers DistanceAt and DirectionAt exactly as a completed one, in any
// query order, including points inside blocked voxels and unreachable ones.
TEST(GeodesicFieldTest, LazyQueriesEqualCompletedField) {
  Rng rng(7);
  for (const int n : {8, 12}) {
    const VoxelGrid g = RandomGrid(n, 1.0f, 4, &rng);
    const Vec3f source = g.CenterOf(RandomFreeVoxel(g, &rng));
    GeodesicField full;
    full.Start(g, source);
    full.Complete();
    GeodesicField lazy;
    lazy.Start(g, source);
    for (int q = 0; q < 300; ++q) {
      const Vec3f p{static_cast<float>(rng.Uniform(0, n)), static_cast<float>(rng.Uniform(0, n)),
                    static_cast<float>(rng.Uniform(0, n))};
      const float expected = full.DistanceAt(p);
      EXPECT_EQ(lazy.DistanceAt(p), expected) << "query " << q;
      const Vec3f de = full.DirectionAt(p), dl = lazy.DirectionAt(p);
      EXPECT_EQ(dl.x, de.x);
      EXPECT_EQ(dl.y, de.y);
      EXPECT_EQ(dl.z, de.z);
    }
    // The cavity centre is enclosed: negative distance and no direction, lazily too.
    GeodesicField fresh;
    fresh.Start(g, source);
    EXPECT_LT(fresh.DistanceAt({3.0f, 3.0f, 3.0f}), 0.0f);
    EXPECT_EQ(Norm(fresh.DirectionAt({3.0f, 3.0f, 3.0f})), 0.0f);
  }
}

// (b) CostAt on a fresh field: the geodesic distance when the point's voxel is well inside
// the horizon, and the lower bound max(Euclidean, horizon) when it is well beyond.
TEST(GeodesicFieldTest, CostAtIsGeodesicInsideHorizonAndLowerBoundBeyond) {
  Rng rng(99);
  const int n = 12;
  const VoxelGrid g = RandomGrid(n, 1.0f, 4, &rng);
  const Vec3f source = g.CenterOf(RandomFreeVoxel(g, &rng));
  GeodesicField full;
  full.Start(g, source);
  full.Complete();
  GeodesicField cost;
  int inside = 0, beyond = 0;
  for (const float horizon : {4.0f, 7.5f}) {
    for (int q = 0; q < 300; ++q) {
      const Vec3f p{static_cast<float>(rng.Uniform(0, n)), static_cast<float>(rng.Uniform(0, n)),
                    static_cast<float>(rng.Uniform(0, n))};
      const int v = g.IndexOf(p);
      if (g.blocked(v)) continue;
      const float geodesic = full.DistanceAt(p);
      const float voxel_distance = full.raw(v) * 0.1f;  // raw is in tenths of a voxel of 1
      cost.Start(g, source);
      const float c = cost.CostAt(p, horizon);
      if (full.raw(v) != kUnreached && voxel_distance < horizon - 1.0f) {
        EXPECT_EQ(c, geodesic) << "inside, query " << q;
        ++inside;
      } else if (full.raw(v) == kUnreached || voxel_distance > horizon + 1.0f) {
        EXPECT_EQ(c, std::max(Distance(p, source), horizon)) << "beyond, query " << q;
        ++beyond;
      }
    }
  }
  EXPECT_GT(inside, 20);
  EXPECT_GT(beyond, 20);
  // The horizon-limited search stops early: a far query expands fewer voxels than all.
  GeodesicField limited;
  limited.Start(g, source);
  (void)limited.CostAt({0.5f, 0.5f, 0.5f}, 2.0f);
  EXPECT_LT(limited.expanded(), full.expanded());
}

// A 20^3 grid with a wall two voxels thick (x voxels 9 and 10) over y voxels 0..15 and the
// full height; the only way past is through y voxels 16..19.
VoxelGrid WallGrid() {
  VoxelGrid g(20, 1);
  // x in [9.4, 10.6] holds centres 9.5, 10.5; y in [-0.1, 16.1] holds centres 0.5..15.5.
  g.Block(MakeShape(BOX, {10.0f, 8.0f, 10.0f}, {1.2f, 16.2f, 20.4f}), 0);
  return g;
}

// (c) Around the wall the geodesic distance is the Euclidean distance plus the detour.
TEST(GeodesicFieldTest, DistanceAroundWallIncludesDetour) {
  const VoxelGrid g = WallGrid();
  const Vec3f source{14.5f, 5.5f, 10.5f}, p{5.5f, 5.5f, 10.5f};
  ASSERT_FALSE(g.LineOfSight(p, source));
  GeodesicField field;
  field.Start(g, source);
  const float d = field.DistanceAt(p);
  // Euclidean: 9. Any path crosses x = 9.5 and x = 10.5 at y >= 16.5, so it is at least
  // |(5.5,5.5)-(9.5,16.5)| + 1 + |(10.5,16.5)-(14.5,5.5)| = 2 sqrt(4^2 + 11^2) + 1 = 24.41,
  // and grid edges (1, 1.4, 1.7) are at least 1.7 / sqrt(3) = 0.9815 of their length:
  // d >= 23.96. The path (5,5) -> (9,16): 7 straight + 4 diagonal = 12.6, one step across,
  // then 12.6 back down gives d <= 26.2.
  EXPECT_GE(d, 23.9f);
  EXPECT_LE(d, 26.2f + 1e-3f);
  EXPECT_GE(d - Distance(p, source), 14.9f);
}

// (c) With no obstacle the geodesic distance is the Euclidean one within a voxel.
TEST(GeodesicFieldTest, DistanceInFreeSpaceIsEuclideanWithinAVoxel) {
  const VoxelGrid g(20, 1);
  Rng rng(3);
  const Vec3f source{10.5f, 10.5f, 10.5f};
  GeodesicField field;
  field.Start(g, source);
  int checked = 0;
  for (int q = 0; q < 400; ++q) {
    // Voxel centres within 7 of the source: the 26-neighbour length of offset a >= b >= c,
    // (a-b) + 1.4 (b-c) + 1.7 c, is between 0.98 and 1.12 times the Euclidean length, so
    // the error is below 0.12 * 7 = 0.84 voxel.
    const Vec3f c = g.CenterOf(g.IndexOf({static_cast<float>(rng.Uniform(3.5, 17.5)),
                                          static_cast<float>(rng.Uniform(3.5, 17.5)),
                                          static_cast<float>(rng.Uniform(3.5, 17.5))}));
    const float e = Distance(c, source);
    if (e > 7.0f) continue;
    EXPECT_NEAR(field.DistanceAt(c), e, 1.0f) << c.x << "," << c.y << "," << c.z;
    ++checked;
  }
  EXPECT_GT(checked, 50);
  // Along an axis and a face diagonal the grid is exact (to the 1.4 ~ sqrt 2 rounding).
  EXPECT_FLOAT_EQ(field.DistanceAt({15.5f, 10.5f, 10.5f}), 5.0f);
  EXPECT_NEAR(field.DistanceAt({14.5f, 14.5f, 10.5f}), 4 * 1.4f, 1e-4f);
  // Off-centre points add their offset from the voxel centre: the source voxel itself is
  // the straight distance to the source.
  EXPECT_NEAR(field.DistanceAt({10.9f, 10.5f, 10.5f}), 0.4f, 1e-5f);
}

// (d) The direction leads round the wall: towards its open end at high y.
TEST(GeodesicFieldTest, DirectionPointsAroundWall) {
  const VoxelGrid g = WallGrid();
  const Vec3f source{14.5f, 5.5f, 10.5f};
  GeodesicField field;
  field.Start(g, source);
  // In the source's plane: the shortest way runs to (9.5, 16.5), direction (4, 11) / 11.7
  // from (5.5, 5.5) and (1, 11) / 11.0 from (8.5, 5.5). Straight at the source would be +x
  // with no y; round the wall the y part dominates.
  for (const Vec3f p : {Vec3f{5.5f, 5.5f, 10.5f}, Vec3f{8.5f, 5.5f, 10.5f}}) {
    const Vec3f d = field.DirectionAt(p);
    EXPECT_NEAR(Norm(d), 1.0f, 1e-4f);
    EXPECT_GT(d.y, 0.5f) << p.x << "," << p.y << "," << p.z;
  }
  // Off the source's plane the way still leads towards the open end.
  const Vec3f d3 = field.DirectionAt({7.5f, 12.5f, 3.5f});
  EXPECT_NEAR(Norm(d3), 1.0f, 1e-4f);
  EXPECT_GT(d3.y, 0.0f);
  // Past the wall's end, in sight of the source, it points at the source.
  const Vec3f q{12.5f, 18.5f, 10.5f};
  const Vec3f dq = field.DirectionAt(q);
  const Vec3f straight = Normalized(source - q);
  EXPECT_GT(Dot(dq, straight), 0.95f);
}

TEST(GeodesicFieldTest, DirectionInFreeSpacePointsAtSource) {
  const VoxelGrid g(16, 1);
  const Vec3f source{8.5f, 8.5f, 8.5f};
  GeodesicField field;
  field.Start(g, source);
  for (const Vec3f p :
       {Vec3f{1.5f, 8.5f, 8.5f}, Vec3f{2.5f, 3.5f, 14.5f}, Vec3f{13.5f, 12.5f, 2.5f}}) {
    // Six hops downhill stay within 26 degrees of the straight line (cos > 0.9).
    EXPECT_GT(Dot(field.DirectionAt(p), Normalized(source - p)), 0.9f);
  }
  // In the source voxel: straight at the source.
  const Vec3f d = field.DirectionAt({8.9f, 8.5f, 8.5f});
  EXPECT_NEAR(d.x, -1.0f, 1e-5f);
}

// (e) Line of sight.
TEST(VoxelGridTest, LineOfSight) {
  const VoxelGrid free_grid(20, 1);
  Rng rng(5);
  for (int i = 0; i < 100; ++i) {
    const Vec3f a{static_cast<float>(rng.Uniform(0, 20)), static_cast<float>(rng.Uniform(0, 20)),
                  static_cast<float>(rng.Uniform(0, 20))};
    const Vec3f b{static_cast<float>(rng.Uniform(0, 20)), static_cast<float>(rng.Uniform(0, 20)),
                  static_cast<float>(rng.Uniform(0, 20))};
    EXPECT_TRUE(free_grid.LineOfSight(a, b));
  }
  const VoxelGrid g = WallGrid();
  EXPECT_FALSE(g.LineOfSight({5.5f, 5.5f, 10.5f}, {14.5f, 5.5f, 10.5f}));
  EXPECT_FALSE(g.LineOfSight({14.5f, 5.5f, 10.5f}, {5.5f, 5.5f, 10.5f}));  // symmetric
  // Diagonal through the wall: from (5, 2, 3) to (15, 12, 17), crossing x = 10 at y = 7.
  EXPECT_FALSE(g.LineOfSight({5.0f, 2.0f, 3.0f}, {15.0f, 12.0f, 17.0f}));
  // Above the wall's end (y = 17.5 > 16) the way is open.
  EXPECT_TRUE(g.LineOfSight({5.5f, 17.5f, 10.5f}, {14.5f, 17.5f, 10.5f}));
  // Alongside the wall, never entering x voxels 9 and 10.
  EXPECT_TRUE(g.LineOfSight({8.5f, 0.5f, 0.5f}, {8.5f, 15.5f, 19.5f}));
  // A segment ending inside the wall sees a blocked voxel.
  EXPECT_FALSE(g.LineOfSight({5.5f, 5.5f, 10.5f}, {10.0f, 5.5f, 10.5f}));
}

int CountBlockedInterior(const VoxelGrid& g) {
  int blocked = 0;
  for (int z = 0; z < g.n(); ++z)
    for (int y = 0; y < g.n(); ++y)
      for (int x = 0; x < g.n(); ++x) blocked += g.blocked(Index(g, x, y, z));
  return blocked;
}

// (e) Block() marks exactly the voxel centres within `inflate` of the shape.
TEST(VoxelGridTest, BlockInflatesByRadius) {
  VoxelGrid g(10, 1);
  EXPECT_EQ(g.n(), 10);
  EXPECT_EQ(g.FreeCount(), 1000);
  EXPECT_EQ(CountBlockedInterior(g), 0);
  const uint64_t version = g.version();

  // Sphere radius 1 at (5, 5, 5), inflated by 0.5: centres within 1.5. The 8 centres at
  // offsets (+-0.5)^3 are 0.866 away; the next ones, (1.5, 0.5, 0.5), are 1.658 away.
  g.Block(MakeShape(SPHERE, {5, 5, 5}, {2, 2, 2}), 0.5f);
  EXPECT_NE(g.version(), version);
  EXPECT_EQ(CountBlockedInterior(g), 8);
  EXPECT_TRUE(g.blocked(g.IndexOf({4.5f, 4.5f, 4.5f})));
  EXPECT_FALSE(g.blocked(g.IndexOf({6.5f, 5.5f, 5.5f})));

  // Inflated by 0.7 (centres within 1.7): also the 6 faces x 4 centres at 1.658 -> 32;
  // (1.5, 1.5, 0.5) at 2.18 stays free.
  g.Clear();
  g.Block(MakeShape(SPHERE, {5, 5, 5}, {2, 2, 2}), 0.7f);
  EXPECT_EQ(CountBlockedInterior(g), 32);
  EXPECT_TRUE(g.blocked(g.IndexOf({6.5f, 5.5f, 5.5f})));
  EXPECT_FALSE(g.blocked(g.IndexOf({6.5f, 6.5f, 5.5f})));
  EXPECT_EQ(g.FreeCount(), 1000 - 32);

  // Box [4, 6]^3: 8 centres inside. Inflated by 0.6, the face neighbours (0.5 away):
  // 6 x 4 = 24 more -> 32; edge neighbours are sqrt(0.5) = 0.707 away.
  g.Clear();
  g.Block(MakeShape(BOX, {5, 5, 5}, {2, 2, 2}), 0.6f);
  EXPECT_EQ(CountBlockedInterior(g), 32);
  // Inflated by 0.75: the 12 edges x 2 centres at 0.707 -> 56; corners are 0.866 away.
  g.Clear();
  g.Block(MakeShape(BOX, {5, 5, 5}, {2, 2, 2}), 0.75f);
  EXPECT_EQ(CountBlockedInterior(g), 56);
  EXPECT_TRUE(g.blocked(g.IndexOf({3.5f, 3.5f, 5.5f})));
  EXPECT_FALSE(g.blocked(g.IndexOf({3.5f, 3.5f, 3.5f})));

  // Cylinder (axis z) of diameter 2 and height 2 at (5, 5, 5), no inflation: radial
  // distance of the centres (4.5 | 5.5, 4.5 | 5.5) is 0.707 < 1, z in {4.5, 5.5}: 8.
  g.Clear();
  g.Block(MakeShape(CYLINDER, {5, 5, 5}, {2, 2, 2}), 0.0f);
  EXPECT_EQ(CountBlockedInterior(g), 8);

  // Clear() frees everything again, but keeps the border blocked.
  g.Clear();
  EXPECT_EQ(CountBlockedInterior(g), 0);
  EXPECT_TRUE(g.blocked(0));
}

TEST(VoxelGridTest, IndexAndCentre) {
  const VoxelGrid g(10, 0.5f);
  EXPECT_EQ(g.n(), 20);
  const int v = g.IndexOf({1.2f, 0.1f, 9.99f});
  // Voxels 2, 0, 19 (floor(x / 0.5)); centres (2.5, 0.5, 19.5) * 0.5.
  EXPECT_EQ(v, Index(g, 2, 0, 19));
  const Vec3f c = g.CenterOf(v);
  EXPECT_FLOAT_EQ(c.x, 1.25f);
  EXPECT_FLOAT_EQ(c.y, 0.25f);
  EXPECT_FLOAT_EQ(c.z, 9.75f);
  // Points outside the arena clamp to the nearest interior voxel.
  EXPECT_EQ(g.IndexOf({-3.0f, 12.0f, 5.1f}), Index(g, 0, 19, 10));
}

}  // namespace
}  // namespace swarm
