#include "world/geodesic.h"

#include <algorithm>
#include <atomic>
#include <cmath>

namespace swarm {

VoxelGrid::VoxelGrid(float arena, float voxel)
    : n_(std::max(1, static_cast<int>(std::ceil(arena / voxel - 1e-4f)))), voxel_(voxel) {
  blocked_.assign(static_cast<size_t>(n_ + 2) * (n_ + 2) * (n_ + 2), 0);
  Clear();
}

namespace {
// Versions are unique across all grids, so a field never mistakes a new grid at the same
// address for the one it searched last.
uint64_t NextGridVersion() {
  static std::atomic<uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

void VoxelGrid::Clear() {
  version_ = NextGridVersion();
  const int m = n_ + 2;
  for (int z = 0; z < m; ++z)
    for (int y = 0; y < m; ++y)
      for (int x = 0; x < m; ++x) {
        const bool border = x == 0 || y == 0 || z == 0 || x == m - 1 || y == m - 1 || z == m - 1;
        blocked_[(static_cast<size_t>(z) * m + y) * m + x] = border ? 1 : 0;
      }
}

void VoxelGrid::Block(const ShapeGeom& shape, float inflate) {
  version_ = NextGridVersion();
  const Vec3f h = HalfExtents(shape);
  const Vec3f lo = shape.center - h - Vec3f{inflate, inflate, inflate};
  const Vec3f hi = shape.center + h + Vec3f{inflate, inflate, inflate};
  auto cell = [&](float v) {
    return std::clamp(static_cast<int>(std::floor(v / voxel_)), 0, n_ - 1);
  };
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
  auto cell = [&](float v) {
    return std::clamp(static_cast<int>(std::floor(v / voxel_)), 0, n_ - 1) + 1;
  };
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
  // Amanatides-Woo traversal in voxel coordinates: every voxel the segment crosses, once.
  const float hi = n_ - 1e-3f;
  float pa[3], pb[3];
  for (int k = 0; k < 3; ++k) {
    pa[k] = std::clamp(a[k] / voxel_, 0.0f, hi);
    pb[k] = std::clamp(b[k] / voxel_, 0.0f, hi);
  }
  const int m = n_ + 2;
  const int stride[3] = {1, m, m * m};
  int idx = 0, step[3], remaining[3];
  float t_max[3], t_delta[3];
  for (int k = 0; k < 3; ++k) {
    const int c = static_cast<int>(pa[k]), e = static_cast<int>(pb[k]);
    idx += (c + 1) * stride[k];
    const float d = pb[k] - pa[k];
    step[k] = d > 0 ? 1 : -1;
    remaining[k] = std::abs(e - c);
    t_delta[k] = d != 0 ? 1.0f / std::fabs(d) : 1e30f;
    t_max[k] = d > 0 ? (c + 1 - pa[k]) * t_delta[k] : (d < 0 ? (pa[k] - c) * t_delta[k] : 1e30f);
  }
  if (blocked_[idx]) return false;
  while (remaining[0] + remaining[1] + remaining[2] > 0) {
    int k = -1;
    for (int j = 0; j < 3; ++j)
      if (remaining[j] > 0 && (k < 0 || t_max[j] < t_max[k])) k = j;
    idx += step[k] * stride[k];
    t_max[k] += t_delta[k];
    --remaining[k];
    if (blocked_[idx]) return false;
  }
  return true;
}

void GeodesicField::Prepare(const VoxelGrid& grid) {
  if (dist_.size() == static_cast<size_t>(grid.size())) return;
  dist_.resize(grid.size());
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
  for (auto& b : buckets_) b.reserve(grid.size() / 16 + 64);
  touched_.reserve(grid.size());
}

void GeodesicField::Start(const VoxelGrid& grid, const Vec3f& source) {
  const bool same_grid = grid_ == &grid && grid_version_ == grid.version() &&
                         dist_.size() == static_cast<size_t>(grid.size());
  Prepare(grid);
  grid_ = &grid;
  grid_version_ = grid.version();

  // Blocked voxels hold 0 so that relaxing into them always fails: one compare per
  // neighbour instead of two. Queries check `blocked` before reading a distance. On the
  // same grid only the voxels the last search touched need resetting.
  if (same_grid) {
    for (const int v : touched_) dist_[v] = grid.blocked(v) ? 0 : kUnreached;
  } else {
    for (int v = 0; v < grid.size(); ++v) dist_[v] = grid.blocked(v) ? 0 : kUnreached;
  }
  touched_.clear();
  source_ = source;
  source_index_ = grid.IndexOf(source);
  valid_ = true;
  dist_[source_index_] = 0;
  touched_.push_back(source_index_);
  for (auto& b : buckets_) b.clear();
  buckets_[0].push_back(source_index_);
  pending_ = 1;
  front_ = 0;
  expanded_ = 0;
}

void GeodesicField::ExpandBucket() {
  std::vector<int>& bucket = buckets_[front_ % 18];
  // Edge weights are 10..17, so nothing is pushed into the bucket being scanned.
  for (const int v : bucket) {
    --pending_;
    if (dist_[v] != front_) continue;  // stale entry
    ++expanded_;
    for (int k = 0; k < 26; ++k) {
      const int w = v + offsets_[k];
      const uint32_t nd = front_ + weights_[k];
      if (nd >= dist_[w]) continue;
      if (dist_[w] == kUnreached) touched_.push_back(w);
      dist_[w] = nd;
      buckets_[nd % 18].push_back(w);
      ++pending_;
    }
  }
  bucket.clear();
  ++front_;
}

void GeodesicField::Complete() {
  while (pending_ > 0) ExpandBucket();
}

bool GeodesicField::Settle(int v, uint32_t limit) {
  while (pending_ > 0 && dist_[v] >= front_ && front_ <= limit) ExpandBucket();
  return dist_[v] < front_;
}

int GeodesicField::QueryVoxel(const Vec3f& p, uint32_t limit) {
  const int v = grid_->IndexOf(p);
  if (v == source_index_ || !grid_->blocked(v)) return v;
  // Inside an inflated obstacle (touching it): use the nearest free neighbour.
  int best = -1;
  for (int k = 0; k < 26; ++k) {
    const int w = v + offsets_[k];
    if (grid_->blocked(w) && w != source_index_) continue;
    if (Settle(w, limit) && (best < 0 || dist_[w] < dist_[best])) best = w;
  }
  return best;
}

float GeodesicField::DistanceAt(const Vec3f& p) {
  const int v = QueryVoxel(p, kUnreached - 1);
  if (v < 0 || !Settle(v, kUnreached - 1)) return -1.0f;
  if (v == source_index_) return Distance(p, source_);
  return dist_[v] * 0.1f * grid_->voxel() + Distance(p, grid_->CenterOf(v));
}

float GeodesicField::CostAt(const Vec3f& p, float horizon) {
  const uint32_t limit = static_cast<uint32_t>(horizon * 10.0f / grid_->voxel());
  const int v = QueryVoxel(p, limit);
  if (v >= 0 && Settle(v, limit)) {
    if (v == source_index_) return Distance(p, source_);
    return dist_[v] * 0.1f * grid_->voxel() + Distance(p, grid_->CenterOf(v));
  }
  return std::max(Distance(p, source_), horizon);
}

int GeodesicField::Downhill(int index) const {
  int best = -1;
  uint32_t best_d = grid_->blocked(index) && index != source_index_ ? kUnreached : dist_[index];
  for (int k = 0; k < 26; ++k) {
    const int w = index + offsets_[k];
    if ((w == source_index_ || !grid_->blocked(w)) && dist_[w] < best_d)
      best_d = dist_[w], best = w;
  }
  return best;
}

Vec3f GeodesicField::DirectionAt(const Vec3f& p) {
  int v = QueryVoxel(p, kUnreached - 1);
  if (v < 0 || !Settle(v, kUnreached - 1)) return {};
  if (v == source_index_) return Normalized(source_ - p);
  Vec3f aim{};
  bool found = false;
  // Every voxel downhill of a final voxel is final.
  for (int hop = 0; hop < 6; ++hop) {
    const int next = Downhill(v);
    if (next < 0) break;
    v = next;
    const Vec3f c = v == source_index_ ? source_ : grid_->CenterOf(v);
    if (found && !grid_->LineOfSight(p, c)) break;
    aim = c;
    found = true;
    if (v == source_index_) break;
  }
  return found ? Normalized(aim - p) : Vec3f{};
}

}  // namespace swarm
