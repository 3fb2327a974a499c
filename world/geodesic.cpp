#include "world/geodesic.h"

#include <algorithm>
#include <cmath>

namespace swarm {

VoxelGrid::VoxelGrid(float arena, float voxel)
    : n_(std::max(1, static_cast<int>(std::ceil(arena / voxel - 1e-4f)))), voxel_(voxel) {
  blocked_.assign(static_cast<size_t>(n_ + 2) * (n_ + 2) * (n_ + 2), 0);
  Clear();
}

void VoxelGrid::Clear() {
  const int m = n_ + 2;
  for (int z = 0; z < m; ++z)
    for (int y = 0; y < m; ++y)
      for (int x = 0; x < m; ++x) {
        const bool border = x == 0 || y == 0 || z == 0 || x == m - 1 || y == m - 1 || z == m - 1;
        blocked_[(static_cast<size_t>(z) * m + y) * m + x] = border ? 1 : 0;
      }
}

void VoxelGrid::Block(const ShapeGeom& shape, float inflate) {
  const Vec3f h = HalfExtents(shape);
  const Vec3f lo = shape.center - h - Vec3f{inflate, inflate, inflate};
  const Vec3f hi = shape.center + h + Vec3f{inflate, inflate, inflate};
  auto cell = [&](float v) { return std::clamp(static_cast<int>(std::floor(v / voxel_)), 0, n_ - 1); };
  const int m = n_ + 2;
  for (int z = cell(lo.z); z <= cell(hi.z); ++z)
    for (int y = cell(lo.y); y <= cell(hi.y); ++y)
      for (int x = cell(lo.x); x <= cell(hi.x); ++x) {
        const Vec3f c{(x + 0.5f) * voxel_, (y + 0.5f) * voxel_, (z + 0.5f) * voxel_};
        if (DistanceToShape(shape, c) <= inflate)
          blocked_[(static_cast<size_t>(z + 1) * m + (y + 1)) * m + (x + 1)] = 1;
      }
}

int VoxelGrid::IndexOf(const Vec3f& p) const {
  auto cell = [&](float v) { return std::clamp(static_cast<int>(std::floor(v / voxel_)), 0, n_ - 1) + 1; };
  const int m = n_ + 2;
  return (cell(p.z) * m + cell(p.y)) * m + cell(p.x);
}

Vec3f VoxelGrid::CenterOf(int index) const {
  const int m = n_ + 2;
  const int x = index % m, y = (index / m) % m, z = index / (m * m);
  return {(x - 0.5f) * voxel_, (y - 0.5f) * voxel_, (z - 0.5f) * voxel_};
}

int64_t VoxelGrid::FreeCount() const {
  int64_t free = 0;
  for (uint8_t b : blocked_) free += b == 0;
  return free;
}

bool VoxelGrid::LineOfSight(const Vec3f& a, const Vec3f& b) const {
  const float length = Distance(a, b);
  const int samples = static_cast<int>(std::ceil(length / (0.5f * voxel_)));
  const Vec3f step = samples > 0 ? (b - a) * (1.0f / samples) : Vec3f{};
  Vec3f p = a;
  for (int i = 0; i <= samples; ++i, p += step)
    if (blocked_[IndexOf(p)]) return false;
  return true;
}

void GeodesicField::Compute(const VoxelGrid& grid, const Vec3f& source) {
  if (dist_.size() != static_cast<size_t>(grid.size())) {
    dist_.assign(grid.size(), kUnreached);
    int k = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int axes = (dx != 0) + (dy != 0) + (dz != 0);
          if (axes == 0) continue;
          offsets_[k] = dz * grid.stride_z() + dy * grid.stride_y() + dx;
          weights_[k] = axes == 1 ? 10 : (axes == 2 ? 14 : 17);
          ++k;
        }
    for (auto& b : buckets_) b.reserve(1024);
  } else {
    std::fill(dist_.begin(), dist_.end(), kUnreached);
  }
  source_ = source;
  source_index_ = grid.IndexOf(source);
  dist_[source_index_] = 0;
  for (auto& b : buckets_) b.clear();
  buckets_[0].push_back(source_index_);
  size_t pending = 1;
  for (uint32_t d = 0; pending > 0; ++d) {
    std::vector<int>& bucket = buckets_[d % 18];
    // Entries pushed into this bucket while it is scanned have distance d + 18 or more.
    for (size_t i = 0; i < bucket.size(); ++i) {
      const int v = bucket[i];
      --pending;
      if (dist_[v] != d) continue;  // stale entry
      for (int k = 0; k < 26; ++k) {
        const int w = v + offsets_[k];
        const uint32_t nd = d + weights_[k];
        if (grid.blocked(w) || nd >= dist_[w]) continue;
        dist_[w] = nd;
        buckets_[nd % 18].push_back(w);
        ++pending;
      }
    }
    bucket.clear();
  }
}

float GeodesicField::DistanceAt(const VoxelGrid& grid, const Vec3f& p) const {
  int v = grid.IndexOf(p);
  if (dist_[v] == kUnreached) v = Downhill(grid, v);
  if (v < 0 || dist_[v] == kUnreached) return -1.0f;
  if (v == source_index_) return Distance(p, source_);
  return dist_[v] * 0.1f * grid.voxel() + Distance(p, grid.CenterOf(v));
}

int GeodesicField::Downhill(const VoxelGrid& grid, int index) const {
  (void)grid;
  int best = -1;
  uint32_t best_d = dist_[index];
  for (int k = 0; k < 26; ++k) {
    const int w = index + offsets_[k];
    if (dist_[w] < best_d) best_d = dist_[w], best = w;
  }
  return best;
}

Vec3f GeodesicField::DirectionAt(const VoxelGrid& grid, const Vec3f& p) const {
  int v = grid.IndexOf(p);
  if (v == source_index_) return Normalized(source_ - p);
  Vec3f aim{};
  bool found = false;
  for (int hop = 0; hop < 6; ++hop) {
    const int next = Downhill(grid, v);
    if (next < 0) break;
    v = next;
    const Vec3f c = v == source_index_ ? source_ : grid.CenterOf(v);
    if (found && !grid.LineOfSight(p, c)) break;
    aim = c;
    found = true;
    if (v == source_index_) break;
  }
  return found ? Normalized(aim - p) : Vec3f{};
}

}  // namespace swarm
