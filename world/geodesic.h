// Geodesic distance over the static obstacles: a voxel occupancy grid (obstacles inflated
// by the drone radius) and one distance field per target, computed by Dijkstra over the
// 26-neighbourhood with integer edge weights 10, 14, 17 (1, sqrt 2, sqrt 3 per voxel) and a
// bucket queue, so one field costs O(voxels).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "world/geometry.h"

namespace swarm {

class VoxelGrid {
 public:
  VoxelGrid() = default;
  // A cubic arena [0, arena]^3 cut into voxels of edge `voxel`.
  VoxelGrid(float arena, float voxel);

  // Marks every voxel whose centre lies within `inflate` of the shape.
  void Block(const ShapeGeom& shape, float inflate);
  void Clear();

  int n() const { return n_; }
  float voxel() const { return voxel_; }
  // Index of the voxel holding p (clamped into the arena).
  int IndexOf(const Vec3f& p) const;
  Vec3f CenterOf(int index) const;
  bool blocked(int index) const { return blocked_[index] != 0; }
  int64_t FreeCount() const;
  // Changes whenever the occupancy changes.
  uint64_t version() const { return version_; }
  // True when the straight segment a-b crosses no blocked voxel.
  bool LineOfSight(const Vec3f& a, const Vec3f& b) const;

  // Padded layout: indices address a (n+2)^3 array whose border is blocked.
  int size() const { return static_cast<int>(blocked_.size()); }
  int stride_y() const { return n_ + 2; }
  int stride_z() const { return (n_ + 2) * (n_ + 2); }

 private:
  int n_ = 0;
  float voxel_ = 1;
  uint64_t version_ = 0;
  std::vector<uint8_t> blocked_;
};

// A distance field from one source, settled lazily: a query expands the Dijkstra search
// only until the voxel it asks about is final, and the search resumes from there on the
// next query. Voxels with a distance below the current bucket are final.
class GeodesicField {
 public:
  static constexpr uint32_t kUnreached = 0xffffffffu;

  // Sizes the buffers for `grid`, so that Start() and queries allocate nothing.
  void Prepare(const VoxelGrid& grid);
  // Starts a new field from `source` over `grid` (which must outlive the field's use).
  void Start(const VoxelGrid& grid, const Vec3f& source);
  // Settles every reachable voxel.
  void Complete();

  // Geodesic distance from p to the source (arena units); negative when unreachable.
  float DistanceAt(const Vec3f& p);
  // As DistanceAt, but searches no farther than `horizon` from the source; beyond it
  // returns the lower bound max(Euclidean distance, horizon).
  float CostAt(const Vec3f& p, float horizon);
  // Unit direction to move from p along the shortest path: towards the farthest of the next
  // few voxels downhill that p sees in a straight line. Zero when unreachable.
  Vec3f DirectionAt(const Vec3f& p);

  bool valid() const { return valid_; }
  void Invalidate() { valid_ = false; }
  int source_index() const { return source_index_; }
  const Vec3f& source() const { return source_; }
  // Voxels expanded since Start() (for benchmarks).
  int64_t expanded() const { return expanded_; }
  // Raw distance in tenths of a voxel; final only below the search front (after Complete()).
  uint32_t raw(int index) const { return dist_[index]; }

 private:
  void ExpandBucket();
  // Expands until voxel v is final, the front passes `limit` (raw units) or nothing is left.
  bool Settle(int v, uint32_t limit);
  // The free voxel nearest to p: p's own, or its best settled neighbour if p's is blocked.
  int QueryVoxel(const Vec3f& p, uint32_t limit);
  int Downhill(int index) const;

  const VoxelGrid* grid_ = nullptr;
  uint64_t grid_version_ = 0;
  std::vector<uint32_t> dist_;
  std::vector<int> touched_;  // voxels whose distance the current search set
  std::vector<int> buckets_[18];
  int offsets_[26] = {};
  uint32_t weights_[26] = {};
  uint32_t front_ = 0;  // every voxel with a distance below front_ is final
  size_t pending_ = 0;
  int64_t expanded_ = 0;
  int source_index_ = -1;
  bool valid_ = false;
  Vec3f source_;
};

}  // namespace swarm
