#include "world/world_state.h"

#include <algorithm>

namespace swarm {

WorldState::WorldState(const WorldModel& model, uint64_t seed)
    : rng(seed),
      target_pos(model.num_targets),
      target_active(model.num_targets, 1),
      grid(model.arena, model.voxel),
      cost_grid(model.arena, model.cost_voxel),
      nav_fields(model.num_targets),
      cost_fields(model.num_targets),
      agent_pos(model.num_agents),
      agent_vel(model.num_agents),
      velocity_integral(model.num_agents),
      wind_rng(seed ^ 0x77696e64ULL),
      target_dist(model.num_agents),
      target_dir(model.num_agents),
      tof(static_cast<size_t>(model.num_agents) * model.tof_count),
      obstacle_tof_sum(model.num_agents),
      agent_target(model.num_agents, 0),
      agent_cluster(model.num_agents, 0),
      target_cluster(model.num_targets, 0),
      prev_target_cluster(model.num_targets, -1),
      island_cost(static_cast<size_t>(model.num_agents) * model.num_targets),
      component(model.num_agents),
      prev_touching_agent(model.num_agents) {
  if (model.scenario.distance() == GEODESIC)
    for (int i = 0; i < model.num_targets; ++i)
      nav_fields[i].Prepare(grid), cost_fields[i].Prepare(cost_grid);
  islands.Reset(model.num_agents, model.num_targets);
  for (auto* v : {&terms.navigation, &terms.organisation, &terms.safety, &terms.swarm,
                  &terms.penalty, &terms.closing})
    v->assign(model.num_agents, 0);
}

WorldScratch::WorldScratch(const WorldModel& model)
    : roots(model.num_agents),
      marks(std::max(model.num_agents, model.num_targets)),
      quota(model.num_targets),
      active_targets(model.num_targets),
      active_cluster(model.num_targets),
      launch_pad(model.num_agents),
      slot_cluster(model.num_agents),
      cost(static_cast<size_t>(model.num_agents) * model.num_agents),
      touching_obstacle(model.num_agents),
      touching_agent(model.num_agents),
      outside(model.num_agents) {}

}  // namespace swarm
