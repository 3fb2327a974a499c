// The per-agent observation terms and rewards of the paper as pure functions
// (Eqs. 2, 3, 5-9 and Algorithm 1). Readings of the garbled formulas are explained in
// docs/paper-mapping.md.
#pragma once

#include <algorithm>
#include <span>
#include <vector>

#include "world/vec.h"

namespace swarm {

// The paper's sigmoid code x / (1 + x) for x >= 0 (Eq. 2); 0 for x <= 0.
inline float PaperSigmoid(float x) { return x > 0 ? x / (1.0f + x) : 0.0f; }

// Eq. 3: reading of one ToF sensor whose ray hit at distance `hit` (negative: no hit)
// with range `range`: 1 at contact, falling linearly to 0 at the range.
inline float TofReading(float hit, float range) {
  if (hit < 0 || hit >= range) return 0.0f;
  return 1.0f - hit / range;
}

// J unit directions spread evenly over the sphere (Fibonacci lattice): the sensor layout.
std::vector<Vec3f> TofDirections(int count);

struct HvcParams {
  int bins = 32;          // K
  float comm_radius = 9;  // D_c
  int others = 22;        // W: agents other than y in the world
};

// Algorithm 1 (HVC): for agent `self` among `positions`, writes 3*K values into `out`
// (the x, y and z histograms, concatenated). Each neighbour within D_c adds
// (1 - sigma(b / D_c)) / (3 W) to the bin of each axis component of its offset.
void HvcHistogram(std::span<const Vec3f> positions, int self, const HvcParams& params,
                  std::span<float> out);

// The offsets from agent `self` to its out.size() / 3 nearest other agents within `radius`,
// divided by `radius`, nearest first; zeros where there are fewer (sensing.nearest_neighbours).
// At most kMaxNearestNeighbours are located; slots beyond stay zero.
inline constexpr int kMaxNearestNeighbours = 64;
void NearestOffsets(std::span<const Vec3f> positions, int self, float radius, std::span<float> out);

struct RewardParams {
  float comm_radius = 9;    // D_c
  float safe_distance = 3;  // D_s
};

// Eq. 5: navigation reward for an agent at distance b from its target.
inline float NavigationReward(float b, const RewardParams& p) {
  return b >= p.safe_distance ? 1.0f - PaperSigmoid((b - p.safe_distance) / p.comm_radius) : 1.0f;
}

// Eq. 6: organisation reward of agent `self`. -1 when a neighbour is closer than D_s or
// no agent is within D_c, and, when `target` is given, when the agent is closer than D_s to
// its target (drones surround a target, they do not sit on it); otherwise the mean over
// neighbours within D_c of (1 - sigma((b - D_s) / D_c)) / 3. 0 for a lone agent in its world
// (-1 there too if it is too close to its target).
float OrganisationReward(std::span<const Vec3f> positions, int self, const RewardParams& p,
                         const Vec3f* target = nullptr);

// Not in the paper: the danger of closing in on what the ToF rays see (obstacles, and the
// arena's walls where the rays sense them). For each
// ray j with a reading tof[j] > 0 (Eq. 3 with range `range`) the drone's surface is
// (1 - tof[j]) * range - radius from the hit along unit direction dirs[j]; moving at
// velocity v, the time to contact is that gap over v . dirs[j]. The danger is the largest
// over the rays of 1 - time / horizon, in [0, 1]: 1 when a ray's hit is within the radius,
// 0 when no ray closes in within `horizon` seconds. `dirs` has one direction per reading.
inline float ClosingDanger(std::span<const float> tof, std::span<const Vec3f> dirs, float range,
                           const Vec3f& v, float radius, float horizon) {
  float danger = 0;
  for (size_t j = 0; j < tof.size(); ++j) {
    if (tof[j] <= 0) continue;
    const float gap = (1.0f - tof[j]) * range - radius;
    if (gap <= 0) return 1.0f;
    const float closing = Dot(v, dirs[j]);
    if (closing <= 0) continue;
    danger = std::max(danger, 1.0f - std::min(1.0f, gap / (closing * horizon)));
  }
  return danger;
}

// Eq. 7: safety reward from the sum of the J ToF readings of obstacles.
inline float SafetyRewardOfSum(float sum) { return 1.0f - PaperSigmoid(sum); }
inline float SafetyReward(std::span<const float> tof) {
  float sum = 0;
  for (float t : tof) sum += t;
  return SafetyRewardOfSum(sum);
}

// Eq. 9: mean over swarms of each swarm's mean RS. `swarm_of[a]` is agent a's swarm in
// [0, swarms); swarms with no agent are skipped.
float MultiSwarmReward(std::span<const float> rs, std::span<const int> swarm_of, int swarms);

}  // namespace swarm
