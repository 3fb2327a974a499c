// The immutable part of a world, compiled once from a Scenario (MuJoCo's mjModel): sizes,
// constants derived from the scenario and the layout of an agent's observation. A World
// holds one const WorldModel beside its mutable WorldState.
#pragma once

#include <array>
#include <vector>

#include "idl/scenario.pb.h"
#include "world/vec.h"

namespace swarm {

// A slice [offset, offset + width) of an agent's observation.
struct ObservationBlock {
  int offset = 0;
  int width = 0;

  int end() const { return offset + width; }
};

// Where each block of an agent's observation lies, in the order World::Observe writes them
// (docs/paper-mapping.md, "Observations"). ObservationSize() is `size`.
struct ObservationLayout {
  explicit ObservationLayout(const Scenario& scenario);

  ObservationBlock direction;   // P, Eq. 1 (3)
  ObservationBlock distance;    // sigma code of the target distance, Eq. 2 (1)
  ObservationBlock hvc;         // HVC histograms x, y, z, Algorithm 1 (3 K)
  ObservationBlock tof;         // ToF readings, Eq. 3 (J)
  ObservationBlock velocity;    // own velocity / max_speed (3)
  ObservationBlock neighbours;  // offsets to the N nearest agents within D_c, / D_c (3 N)
  int size = 0;                 // floats per agent

  // Every block, in order.
  std::array<ObservationBlock, 6> blocks() const {
    return {direction, distance, hvc, tof, velocity, neighbours};
  }
};

// What each block of the observation is, for messages that compare layouts (swarm_eval's
// refusal of a checkpoint, the training overlay's check): its name, the member of
// ObservationLayout that holds it, what a count of it is and how many the scenario gives.
struct ObservationBlockInfo {
  const char* name;
  ObservationBlock ObservationLayout::*block;
  const char* unit;
  int (*count)(const Scenario&);
};
extern const std::array<ObservationBlockInfo, 6> kObservationBlocks;

struct WorldModel {
  explicit WorldModel(const Scenario& scenario);

  Scenario scenario;
  int num_agents = 0;
  int num_targets = 0;
  int bins = 0;                       // K, HVC bins per axis
  int tof_count = 0;                  // J
  int neighbours = 0;                 // N, nearest-neighbour offsets observed
  float arena = 0;                    // edge of the cubic arena [0, arena]^3
  float dt = 0;                       // physics time step
  float radius = 0;                   // drone radius
  float ds = 0;                       // D_s, safe distance
  float dc = 0;                       // D_c, communication radius
  float sensor_range = 0;             // D_sen
  Vec3f spawn_lo, spawn_hi;           // where agents spawn: agents.spawn_box or the arena
  Vec3f respawn_lo, respawn_hi;       // where they respawn: agents.respawn_box or the above
  Vec3f target_lo, target_hi;         // where random targets go: targets.spawn_box or the arena
  std::vector<Vec3f> tof_directions;  // J unit rays (TofDirections)
  float voxel = 0;                    // edge of the navigation grid's voxels (EffectiveVoxelSize)
  float cost_voxel = 0;               // edge of the assignment-cost grid's voxels, twice as large
  float multi_swarm_weight = 0;       // w_ms: rewards.multi_swarm_weight or its default
  ObservationLayout observation;
};

}  // namespace swarm
