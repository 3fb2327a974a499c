// Tests for world/sensing.h: the observation codes and rewards of the paper (Eqs. 2, 3,
// 5-9, Algorithm 1) on hand-placed agents with hand-computed values.
#include "world/sensing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/rng.h"

namespace swarm {
namespace {

TEST(PaperSigmoidTest, Values) {
  EXPECT_EQ(PaperSigmoid(0.0f), 0.0f);
  EXPECT_EQ(PaperSigmoid(-2.0f), 0.0f);        // 0 for x <= 0
  EXPECT_FLOAT_EQ(PaperSigmoid(1.0f), 0.5f);   // 1 / 2
  EXPECT_FLOAT_EQ(PaperSigmoid(3.0f), 0.75f);  // 3 / 4
  EXPECT_FLOAT_EQ(PaperSigmoid(0.25f), 0.2f);  // 0.25 / 1.25
  EXPECT_LT(PaperSigmoid(1e6f), 1.0f);
  EXPECT_GT(PaperSigmoid(1e6f), 0.999f);
}

TEST(TofReadingTest, LinearFromContactToRange) {
  EXPECT_EQ(TofReading(-1.0f, 7.0f), 0.0f);  // no hit
  EXPECT_EQ(TofReading(0.0f, 7.0f), 1.0f);   // contact
  EXPECT_FLOAT_EQ(TofReading(3.5f, 7.0f), 0.5f);
  EXPECT_FLOAT_EQ(TofReading(1.75f, 7.0f), 0.75f);
  EXPECT_EQ(TofReading(7.0f, 7.0f), 0.0f);  // at the range
  EXPECT_EQ(TofReading(9.0f, 7.0f), 0.0f);  // beyond it
}

TEST(TofDirectionsTest, UnitCountAndEvenlySpread) {
  EXPECT_TRUE(TofDirections(0).empty());
  for (const int count : {18, 64}) {
    const std::vector<Vec3f> dirs = TofDirections(count);
    ASSERT_EQ(static_cast<int>(dirs.size()), count);
    Vec3f mean;
    for (const Vec3f& d : dirs) {
      EXPECT_NEAR(Norm(d), 1.0f, 1e-5f);
      mean += d * (1.0f / count);
    }
    // Evenly spread directions cancel out.
    EXPECT_LT(Norm(mean), 0.05f) << count;
    // No two sensors crowd together: N caps on the unit sphere have a spacing of about
    // sqrt(4 pi / N) (0.84 for 18, 0.44 for 64); require half of it.
    const float spacing = 0.5f * std::sqrt(4.0f * 3.14159265f / count);
    for (int i = 0; i < count; ++i)
      for (int j = 0; j < i; ++j) EXPECT_GT(Distance(dirs[i], dirs[j]), spacing) << i << "," << j;
    // No gap: N caps of angular radius t cover the sphere only if N 2 pi (1 - cos t) >= 4 pi,
    // i.e. cos t <= 1 - 2 / N; an even layout covers within twice that: every direction has
    // a sensor with cos >= 1 - 8 / N (0.56 for 18, 0.875 for 64).
    Rng rng(11);
    for (int q = 0; q < 2000; ++q) {
      const Vec3f v =
          Normalized(Vec3f{static_cast<float>(rng.Normal()), static_cast<float>(rng.Normal()),
                           static_cast<float>(rng.Normal())});
      float best = -1;
      for (const Vec3f& d : dirs) best = std::max(best, Dot(v, d));
      EXPECT_GE(best, 1.0f - 8.0f / count);
    }
  }
}

// Algorithm 1 with K = 4 bins per axis, D_c = 8, W = 4 other agents: weight scale
// 1 / (3 W) = 1 / 12; bin of an offset component d is floor((d + 8) / 16 * 4), clamped.
TEST(HvcHistogramTest, HandPlacedNeighbours) {
  const Vec3f self{10, 10, 10};
  const std::vector<Vec3f> positions = {
      {12, 10, 10},  // 0: offset (2, 0, 0), b = 2
      self,          // 1: the agent itself
      {10, 4, 10},   // 2: offset (0, -6, 0), b = 6
      {18, 10, 10},  // 3: offset (8, 0, 0), b = 8 = D_c: counted, x bin 4 clamps to 3
      {16, 16, 10},  // 4: offset (6, 6, 0), b = 8.49 > D_c: ignored (components are in range)
  };
  const HvcParams params{4, 8.0f, 4};
  std::vector<float> out(12, 7.0f);  // stale values must be overwritten
  HvcHistogram(positions, 1, params, out);
  // Weights (1 - sigma(b / 8)) / 12:
  const float w0 = (1.0f - 0.2f) / 12;         // sigma(0.25) = 0.25 / 1.25 = 0.2
  const float w2 = (1.0f - 3.0f / 7.0f) / 12;  // sigma(0.75) = 0.75 / 1.75 = 3 / 7
  const float w3 = (1.0f - 0.5f) / 12;         // sigma(1) = 0.5
  // Bins: offset 0 -> floor(2) = 2; 2 -> floor(2.5) = 2; -6 -> floor(0.5) = 0; 8 -> 4 -> 3.
  const std::vector<float> expected = {
      0,  0, w0 + w2,      w3,  // x: neighbour 0 and 2 in bin 2, neighbour 3 clamped to 3
      w2, 0, w0 + w3,      0,   // y: neighbour 2 in bin 0, the others at offset 0 in bin 2
      0,  0, w0 + w2 + w3, 0};  // z: all at offset 0
  for (int i = 0; i < 12; ++i) EXPECT_NEAR(out[i], expected[i], 1e-6f) << "entry " << i;
}

// Nearest neighbours within D_c = 8, nearest first, offsets / D_c, zeros in the spare slots.
TEST(NearestOffsetsTest, NearestFirstWithinRadius) {
  const std::vector<Vec3f> positions = {
      {16, 10, 10},  // 0: b = 6
      {10, 10, 10},  // 1: the agent itself
      {10, 8, 10},   // 2: b = 2
      {10, 10, 19},  // 3: b = 9 > D_c: not seen
      {7, 10, 14},   // 4: b = 5
  };
  std::vector<float> out(12, 7.0f);  // 4 slots; stale values must be overwritten
  NearestOffsets(positions, 1, 8.0f, out);
  const std::vector<float> expected = {0,        -2 / 8.0f, 0, -3 / 8.0f, 0, 4 / 8.0f,
                                       6 / 8.0f, 0,         0, 0,         0, 0};
  for (int i = 0; i < 12; ++i) EXPECT_FLOAT_EQ(out[i], expected[i]) << "entry " << i;
  // One slot keeps only the nearest, whatever the order the agents come in.
  std::vector<float> one(3);
  NearestOffsets(positions, 1, 8.0f, one);
  EXPECT_FLOAT_EQ(one[1], -2 / 8.0f);
  EXPECT_FLOAT_EQ(one[0], 0);
  // A lone agent sees nothing.
  NearestOffsets(std::vector<Vec3f>{{1, 2, 3}}, 0, 8.0f, out);
  for (const float v : out) EXPECT_EQ(v, 0.0f);
}

TEST(HvcHistogramTest, LoneAgentAndFarNeighboursGiveZeros) {
  const std::vector<Vec3f> positions = {{0, 0, 0}, {20, 0, 0}, {0, -9.5f, 0}};
  const HvcParams params{8, 9.0f, 2};
  std::vector<float> out(24, 1.0f);
  HvcHistogram(positions, 0, params, out);
  for (const float v : out) EXPECT_EQ(v, 0.0f);
  HvcHistogram(std::vector<Vec3f>{{1, 2, 3}}, 0, params, out);
  for (const float v : out) EXPECT_EQ(v, 0.0f);
}

TEST(HvcHistogramTest, LowestBinForNegativeOffsets) {
  // K = 2, D_c = 4, W = 1: offset (-2, -1, 3) has b = sqrt(14) = 3.742 <= 4; weight
  // (1 - sigma(b / 4)) / 3 = (1 - 3.742 / 7.742) / 3 = 0.17222; bins floor((d + 4) / 8 * 2):
  // -2 -> 0 (0.5), -1 -> 0 (0.75), 3 -> 1 (1.75).
  const std::vector<Vec3f> positions = {{5, 5, 5}, {3, 4, 8}};
  std::vector<float> out(6);
  HvcHistogram(positions, 0, HvcParams{2, 4.0f, 1}, out);
  const float b = std::sqrt(14.0f);
  const float w = (1.0f - b / 4.0f / (1.0f + b / 4.0f)) / 3.0f;
  EXPECT_NEAR(w, 0.17222f, 1e-4f);
  const std::vector<float> expected = {w, 0, w, 0, 0, w};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(out[i], expected[i], 1e-6f) << "entry " << i;
}

TEST(NavigationRewardTest, Eq5) {
  const RewardParams p{9.0f, 3.0f};            // D_c = 9, D_s = 3
  EXPECT_EQ(NavigationReward(0.0f, p), 1.0f);  // inside D_s
  EXPECT_EQ(NavigationReward(2.9f, p), 1.0f);
  EXPECT_EQ(NavigationReward(3.0f, p), 1.0f);                         // 1 - sigma(0)
  EXPECT_FLOAT_EQ(NavigationReward(9.0f, p), 0.6f);                   // 1 - sigma(6/9) = 1 - 0.4
  EXPECT_FLOAT_EQ(NavigationReward(12.0f, p), 0.5f);                  // 1 - sigma(1)
  EXPECT_FLOAT_EQ(NavigationReward(30.0f, p), 0.25f);                 // 1 - sigma(3)
  EXPECT_GT(NavigationReward(10.0f, p), NavigationReward(11.0f, p));  // falls with distance
}

TEST(OrganisationRewardTest, TooCloseIsMinusOne) {
  const RewardParams p{9.0f, 3.0f};
  // Agent 0 has one neighbour in the band (6) and one closer than D_s (2).
  const std::vector<Vec3f> positions = {{0, 0, 0}, {6, 0, 0}, {0, 2, 0}};
  EXPECT_EQ(OrganisationReward(positions, 0, p), -1.0f);
  EXPECT_EQ(OrganisationReward(positions, 2, p), -1.0f);
  // Agent 1: neighbours at 6 and sqrt(36 + 4) = 6.32, none too close:
  // ((1 - sigma(3/9)) + (1 - sigma(3.3246/9))) / (3 * 2), sigma(x) = x / (1 + x).
  const float b = std::sqrt(40.0f);
  const float t2 = 1.0f - ((b - 3) / 9) / (1 + (b - 3) / 9);
  EXPECT_NEAR(OrganisationReward(positions, 1, p), (0.75f + t2) / 6, 1e-6f);
}

TEST(OrganisationRewardTest, IsolatedIsMinusOne) {
  const RewardParams p{9.0f, 3.0f};
  const std::vector<Vec3f> positions = {{0, 0, 0}, {10, 0, 0}, {0, 0, -20}};
  for (int a = 0; a < 3; ++a) EXPECT_EQ(OrganisationReward(positions, a, p), -1.0f) << a;
}

TEST(OrganisationRewardTest, InBandHandValue) {
  const RewardParams p{9.0f, 3.0f};
  // Agent 0's neighbours: at 3 (= D_s, allowed): 1 - sigma(0) = 1; at 6: 1 - sigma(1/3) =
  // 0.75; at 12: beyond D_c, not counted. Mean over 2 neighbours of the terms / 3:
  // (1 + 0.75) / 6 = 0.2916667.
  const std::vector<Vec3f> positions = {{5, 5, 5}, {5, 8, 5}, {5, 5, 11}, {17, 5, 5}};
  EXPECT_NEAR(OrganisationReward(positions, 0, p), 1.75f / 6.0f, 1e-6f);
}

TEST(OrganisationRewardTest, LoneAgentIsZero) {
  const std::vector<Vec3f> positions = {{1, 1, 1}};
  EXPECT_EQ(OrganisationReward(positions, 0, RewardParams{}), 0.0f);
}

TEST(SafetyRewardTest, Eq7) {
  EXPECT_EQ(SafetyReward(std::vector<float>{}), 1.0f);
  EXPECT_EQ(SafetyReward(std::vector<float>{0, 0, 0}), 1.0f);
  EXPECT_FLOAT_EQ(SafetyReward(std::vector<float>{0.5f, 0.5f}), 0.5f);   // 1 - sigma(1)
  EXPECT_FLOAT_EQ(SafetyReward(std::vector<float>{1, 1, 1}), 0.25f);     // 1 - sigma(3)
  EXPECT_FLOAT_EQ(SafetyReward(std::vector<float>{0.25f, 0, 0}), 0.8f);  // 1 - 0.2
}

TEST(ClosingDangerTest, TimeToContactAlongTheRaysOverTheHorizon) {
  const std::vector<Vec3f> dirs = {{1, 0, 0}, {0, 1, 0}};
  // Ray x reads 0.75 of range 4: the hit is 1 away, the surface 0.5 (radius 0.5).
  const std::vector<float> tof = {0.75f, 0};
  // Closing at 1 unit/s: contact in 0.5 s, half the 1 s horizon.
  EXPECT_FLOAT_EQ(ClosingDanger(tof, dirs, 4, {1, 0, 0}, 0.5f, 1), 0.5f);
  // Twice as fast: 0.25 s, danger 0.75; at a horizon of 0.25 s, 0.
  EXPECT_FLOAT_EQ(ClosingDanger(tof, dirs, 4, {2, 0, 0}, 0.5f, 1), 0.75f);
  EXPECT_FLOAT_EQ(ClosingDanger(tof, dirs, 4, {2, 0, 0}, 0.5f, 0.25f), 0.0f);
  // Moving away, along the free ray, or hovering: no danger.
  EXPECT_EQ(ClosingDanger(tof, dirs, 4, {-1, 0, 0}, 0.5f, 1), 0.0f);
  EXPECT_EQ(ClosingDanger(tof, dirs, 4, {0, 3, 0}, 0.5f, 1), 0.0f);
  EXPECT_EQ(ClosingDanger(tof, dirs, 4, {}, 0.5f, 1), 0.0f);
  // Only the speed along the ray counts: (1, 1, 0) closes at 1 along x.
  EXPECT_FLOAT_EQ(ClosingDanger(tof, dirs, 4, {1, 1, 0}, 0.5f, 1), 0.5f);
  // The largest over the rays, in either order: x closes in 0.5 s, y (reading 0.8: gap 0.3)
  // in 0.3 s.
  EXPECT_FLOAT_EQ(ClosingDanger(std::vector<float>{0.75f, 0.8f}, dirs, 4, {1, 1, 0}, 0.5f, 1),
                  0.7f);
  const std::vector<Vec3f> swapped = {{0, 1, 0}, {1, 0, 0}};
  EXPECT_FLOAT_EQ(ClosingDanger(std::vector<float>{0.8f, 0.75f}, swapped, 4, {1, 1, 0}, 0.5f, 1),
                  0.7f);
  // A ray's hit within the radius (contact) gives 1 whatever the speed.
  EXPECT_FLOAT_EQ(ClosingDanger(std::vector<float>{0.75f, 0.875f}, dirs, 4, {1, 1, 0}, 0.5f, 1),
                  1.0f);
  EXPECT_EQ(ClosingDanger(std::vector<float>{0.9f, 0}, dirs, 4, {}, 0.5f, 1), 1.0f);
}

TEST(MultiSwarmRewardTest, Eq9MeanOfSwarmMeans) {
  // Swarm 0: (1 + 3) / 2 = 2; swarm 1: no agent, skipped; swarm 2: (5 + 10) / 2 = 7.5.
  // Mean over the two present swarms: (2 + 7.5) / 2 = 4.75 (with equal swarms this is also
  // the agent mean; the unbalanced case below tells them apart).
  EXPECT_FLOAT_EQ(
      MultiSwarmReward(std::vector<float>{1, 3, 5, 10}, std::vector<int>{0, 0, 2, 2}, 3), 4.75f);
  // Unbalanced: swarm 0 = {1, 2, 3} -> 2, swarm 1 = {10} -> 10: (2 + 10) / 2 = 6, while the
  // plain agent mean would be 4.
  EXPECT_FLOAT_EQ(
      MultiSwarmReward(std::vector<float>{1, 10, 2, 3}, std::vector<int>{0, 1, 0, 0}, 2), 6.0f);
  EXPECT_EQ(MultiSwarmReward(std::vector<float>{}, std::vector<int>{}, 2), 0.0f);
}

}  // namespace
}  // namespace swarm

namespace swarm {
namespace {

// An agent 2 from its target (D_s = 3) is too close to it: -1, whatever its neighbours; at
// 4 from it the neighbour term applies: neighbour at 6, (1 - sigma(3 / 9)) / 3 = 0.25.
TEST(OrganisationRewardTest, TooCloseToTheTargetIsMinusOne) {
  const RewardParams p{9, 3};
  const std::vector<Vec3f> positions = {{0, 0, 0}, {6, 0, 0}};
  const Vec3f near_target{2, 0, 0}, far_target{-4, 0, 0};
  EXPECT_EQ(OrganisationReward(positions, 0, p, &near_target), -1.0f);
  EXPECT_NEAR(OrganisationReward(positions, 0, p, &far_target), 0.25f, 1e-6);
  EXPECT_NEAR(OrganisationReward(positions, 0, p), 0.25f, 1e-6);
  const std::vector<Vec3f> alone = {{0, 0, 0}};
  EXPECT_EQ(OrganisationReward(alone, 0, p, &near_target), -1.0f);
  EXPECT_EQ(OrganisationReward(alone, 0, p, &far_target), 0.0f);
}

}  // namespace
}  // namespace swarm
