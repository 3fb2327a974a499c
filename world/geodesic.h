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
  // True when the straight segment a-b crosses no blocked voxel (sampled at voxel / 2).
  bool LineOfSight(const Vec3f& a, const Vec3f& b) const;

  // Padded layout: indices address a (n+2)^3 array whose border is blocked.
  int size() const { return static_cast<int>(blocked_.size()); }
  int stride_y() const { return n_ + 2; }
  int stride_z() const { return (n_ + 2) * (n_ + 2); }

 private:
  int n_ = 0;
  float voxel_ = 1;
  std::vector<uint8_t> blocked_;
};

class GeodesicField {
 public:
  static constexpr uint32_t kUnreached = 0xffffffffu;

  // Recomputes the field from `source` over `grid`. Allocation-free after the first call.
  void Compute(const VoxelGrid& grid, const Vec3f& source);

  // Geodesic distance from p to the source (arena units); negative when unreachable.
  float DistanceAt(const VoxelGrid& grid, const Vec3f& p) const;
  // Unit direction to move from p along the shortest path: towards the farthest of the next
  // few voxels downhill that p sees in a straight line. Zero when unreachable.
  Vec3f DirectionAt(const VoxelGrid& grid, const Vec3f& p) const;

  int source_index() const { return source_index_; }
  uint32_t raw(int index) const { return dist_[index]; }

 private:
  int Downhill(const VoxelGrid& grid, int index) const;

  std::vector<uint32_t> dist_;
  std::vector<int> buckets_[18];
  int offsets_[26] = {};
  uint32_t weights_[26] = {};
  int source_index_ = -1;
  Vec3f source_;
};

}  // namespace swarm
