#include "world/sensing.h"

#include <algorithm>
#include <cmath>

namespace swarm {

std::vector<Vec3f> TofDirections(int count) {
  std::vector<Vec3f> dirs;
  dirs.reserve(count);
  const float golden = static_cast<float>(M_PI * (3.0 - std::sqrt(5.0)));
  for (int i = 0; i < count; ++i) {
    const float z = 1.0f - 2.0f * (i + 0.5f) / count;
    const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
    const float phi = golden * i;
    dirs.push_back({r * std::cos(phi), r * std::sin(phi), z});
  }
  return dirs;
}

void HvcHistogram(std::span<const Vec3f> positions, int self, const HvcParams& p,
                  std::span<float> out) {
  std::fill(out.begin(), out.end(), 0.0f);
  const Vec3f me = positions[self];
  const float weight_scale = 1.0f / (3.0f * std::max(1, p.others));
  const float dc = p.comm_radius;
  const float dc2 = dc * dc;
  for (int x = 0; x < static_cast<int>(positions.size()); ++x) {
    if (x == self) continue;
    const Vec3f d = positions[x] - me;
    const float b2 = Dot(d, d);
    if (b2 > dc2) continue;
    const float w = (1.0f - PaperSigmoid(std::sqrt(b2) / dc)) * weight_scale;
    for (int k = 0; k < 3; ++k) {
      int j = static_cast<int>(std::floor((d[k] + dc) / (2 * dc) * p.bins));
      j = std::clamp(j, 0, p.bins - 1);
      out[k * p.bins + j] += w;
    }
  }
}

void NearestOffsets(std::span<const Vec3f> positions, int self, float radius,
                    std::span<float> out) {
  std::fill(out.begin(), out.end(), 0.0f);
  const int count = std::min(static_cast<int>(out.size() / 3), kMaxNearestNeighbours);
  if (count == 0) return;
  // Insertion into a list of the nearest `count` so far, by squared distance.
  float best[kMaxNearestNeighbours];
  int found = 0;
  const Vec3f me = positions[self];
  for (int x = 0; x < static_cast<int>(positions.size()); ++x) {
    if (x == self) continue;
    const Vec3f d = positions[x] - me;
    const float b2 = Dot(d, d);
    if (b2 > radius * radius || (found == count && b2 >= best[found - 1])) continue;
    int i = found < count ? found++ : count - 1;
    for (; i > 0 && best[i - 1] > b2; --i) {
      best[i] = best[i - 1];
      std::copy_n(&out[3 * (i - 1)], 3, &out[3 * i]);
    }
    best[i] = b2;
    for (int k = 0; k < 3; ++k) out[3 * i + k] = d[k] / radius;
  }
}

float OrganisationReward(std::span<const Vec3f> positions, int self, const RewardParams& p,
                         const Vec3f* target) {
  const Vec3f me = positions[self];
  if (target != nullptr && Distance(*target, me) < p.safe_distance) return -1.0f;
  if (positions.size() < 2) return 0.0f;
  float sum = 0;
  int neighbours = 0;
  for (int x = 0; x < static_cast<int>(positions.size()); ++x) {
    if (x == self) continue;
    const float b = Distance(positions[x], me);
    if (b < p.safe_distance) return -1.0f;
    if (b < p.comm_radius) {
      sum += 1.0f - PaperSigmoid((b - p.safe_distance) / p.comm_radius);
      ++neighbours;
    }
  }
  if (neighbours == 0) return -1.0f;
  return sum / (3.0f * neighbours);
}

float MultiSwarmReward(std::span<const float> rs, std::span<const int> swarm_of, int swarms) {
  float total = 0;
  int present = 0;
  for (int s = 0; s < swarms; ++s) {
    float sum = 0;
    int n = 0;
    for (size_t a = 0; a < rs.size(); ++a) {
      if (swarm_of[a] == s) sum += rs[a], ++n;
    }
    if (n > 0) total += sum / n, ++present;
  }
  return present > 0 ? total / present : 0.0f;
}

}  // namespace swarm
