#include "world/world_model.h"

#include "world/geometry.h"
#include "world/scenario.h"
#include "world/sensing.h"

namespace swarm {

ObservationLayout::ObservationLayout(const Scenario& s) {
  const Sensing& sen = s.sensing();
  int offset = 0;
  auto next = [&offset](int width) {
    const ObservationBlock b{offset, width};
    offset += width;
    return b;
  };
  direction = next(3);
  distance = next(1);
  hvc = next(3 * sen.histogram_bins());
  tof = next(sen.tof_sensors());
  velocity = next(3);
  neighbours = next(3 * sen.nearest_neighbours());
  size = offset;
}

const std::array<ObservationBlockInfo, 6> kObservationBlocks = {{
    {"direction", &ObservationLayout::direction, "target-direction components",
     [](const Scenario&) { return 3; }},
    {"distance", &ObservationLayout::distance, "target-distance codes",
     [](const Scenario&) { return 1; }},
    {"hvc", &ObservationLayout::hvc, "HVC bins per axis",
     [](const Scenario& s) { return s.sensing().histogram_bins(); }},
    {"tof", &ObservationLayout::tof, "ToF readings",
     [](const Scenario& s) { return s.sensing().tof_sensors(); }},
    {"velocity", &ObservationLayout::velocity, "velocity components",
     [](const Scenario&) { return 3; }},
    {"neighbours", &ObservationLayout::neighbours, "nearest-neighbour offsets",
     [](const Scenario& s) { return s.sensing().nearest_neighbours(); }},
}};

WorldModel::WorldModel(const Scenario& s)
    : scenario(s),
      num_agents(s.agents().count()),
      num_targets(s.targets().count()),
      bins(s.sensing().histogram_bins()),
      tof_count(s.sensing().tof_sensors()),
      neighbours(s.sensing().nearest_neighbours()),
      arena(s.arena_size()),
      dt(s.physics().time_step()),
      radius(s.agents().radius()),
      ds(s.sensing().safe_distance()),
      dc(s.sensing().comm_radius()),
      sensor_range(s.sensing().sensor_range()),
      spawn_lo{0, 0, 0},
      spawn_hi{arena, arena, arena},
      target_lo{0, 0, 0},
      target_hi{arena, arena, arena},
      tof_directions(TofDirections(tof_count)),
      voxel(EffectiveVoxelSize(s)),
      cost_voxel(2 * EffectiveVoxelSize(s)),
      multi_swarm_weight(s.rewards().has_multi_swarm_weight() ? s.rewards().multi_swarm_weight()
                         : s.targets().count() > 1            ? 0.5f
                                                              : 0.0f),
      observation(s) {
  if (s.agents().has_spawn_box()) {
    spawn_lo = ToVec(s.agents().spawn_box().min());
    spawn_hi = ToVec(s.agents().spawn_box().max());
  }
  respawn_lo = spawn_lo, respawn_hi = spawn_hi;
  if (s.agents().has_respawn_box()) {
    respawn_lo = ToVec(s.agents().respawn_box().min());
    respawn_hi = ToVec(s.agents().respawn_box().max());
  }
  if (s.targets().has_spawn_box()) {
    target_lo = ToVec(s.targets().spawn_box().min());
    target_hi = ToVec(s.targets().spawn_box().max());
  }
}

}  // namespace swarm
