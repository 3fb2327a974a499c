// The mutable part of a world (MuJoCo's mjData): what changes from step to step, and the
// per-step scratch buffers, each sized once from the WorldModel so that a step allocates
// nothing. Bullet's objects stay in World.
#pragma once

#include <cstdint>
#include <vector>

#include "common/rng.h"
#include "idl/scenario.pb.h"
#include "world/geodesic.h"
#include "world/geometry.h"
#include "world/islands.h"
#include "world/vec.h"
#include "world/world_model.h"

namespace swarm {

// Per-agent reward terms of the last step (Eqs. 5-9 and the penalties).
struct RewardTerms {
  std::vector<float> navigation;    // Rn, Eq. 5
  std::vector<float> organisation;  // Ro, Eq. 6
  std::vector<float> safety;        // Rs, Eq. 7
  std::vector<float> swarm;         // RS, Eq. 8 (weighted)
  std::vector<float> penalty;       // collisions and exits
  std::vector<float> closing;       // ClosingDanger, not in the paper (rewards.closing_weight)
  float multi_swarm = 0;            // Rms, Eq. 9
};

// Events of the last step.
struct StepEvents {
  int obstacle_collisions = 0;  // agents that touched an obstacle
  int agent_collisions = 0;     // agents that started touching another agent
  int exits = 0;                // agents that left the arena
  int scheduled = 0;            // scenario events (Scenario.events) that fired
};

// Where an obstacle or a target is along its Motion.
struct Mover {
  Motion motion;
  Vec3f start, axis, goal;
  int waypoint = 0, dwell = 0;
  float t0 = 0;  // when the motion began (OSCILLATE's time origin), in seconds

  bool moving() const { return motion.pattern() != Motion::STATIC; }
};

struct WorldState {
  // `seed` drives every random choice after construction.
  WorldState(const WorldModel& model, uint64_t seed);
  // The geodesic fields point into the grids.
  WorldState(const WorldState&) = delete;
  WorldState& operator=(const WorldState&) = delete;

  Rng rng;
  int step = 0;

  // Obstacles (one mover per obstacle, STATIC for static ones) and targets.
  std::vector<Mover> obstacle_movers;
  std::vector<ShapeGeom> obstacle_geom;
  std::vector<Mover> target_movers;
  std::vector<Vec3f> target_pos;
  // Whether each obstacle is in the world and each target tracked (Obstacle.inactive,
  // Target.inactive and the events that change them).
  std::vector<uint8_t> obstacle_active, target_active;
  // Scenario events: the next one to fire, and the consecutive steps with at least 80% of
  // the agents surrounding since it was armed.
  int next_event = 0;
  int surround_streak = 0;

  // Static obstacles, inflated by the drone radius, and the per-target fields over them.
  VoxelGrid grid;
  VoxelGrid cost_grid;  // voxels twice as large, for assignment costs
  std::vector<GeodesicField> nav_fields, cost_fields;

  std::vector<Vec3f> agent_pos, agent_vel;
  // The velocity controller's integral term of each agent (Agents.integral_time).
  std::vector<Vec3f> velocity_integral;
  // Wind gusts (Wind): their own random stream, so that wind leaves every other draw alone.
  Rng wind_rng;
  Vec3f gust;
  // Sensors: distance and direction P to the assigned target, ToF readings (num_agents * J).
  std::vector<float> target_dist;
  std::vector<Vec3f> target_dir;
  std::vector<float> tof;
  std::vector<float> obstacle_tof_sum;  // per agent: Eq. 7's sum, the arena's walls left out

  // Island modelling: target and cluster of each agent, cluster of each target, and the
  // clusters the current assignment was made for (-1 before the first).
  std::vector<int> agent_target, agent_cluster, target_cluster, prev_target_cluster;
  int num_clusters = 0;
  // The decentralised assignment (Islands.assignment), and the costs it reads: agent x
  // target, each agent's row refreshed every reassign_period steps, staggered.
  DecentralisedAssignment islands;
  std::vector<float> island_cost;
  // Communication graph: component of each agent, and their number.
  std::vector<int> component;
  int num_components = 0;

  std::vector<char> prev_touching_agent;  // contacts of the step before, for new collisions
  RewardTerms terms;
  StepEvents events;

  // Counters for benchmarks (World's accessors of the same names say what they count).
  double geodesic_seconds = 0;
  int64_t geodesic_updates = 0;
  int64_t spawn_failures = 0;
};

// Buffers used within one step and meaningless between steps.
struct WorldScratch {
  explicit WorldScratch(const WorldModel& model);

  std::vector<int> roots;  // union-find roots of the communication graph
  std::vector<int> marks;  // max(agents, targets) ints for clustering and numbering
  std::vector<int> quota;  // agents per cluster
  std::vector<int> active_targets, active_cluster;  // the tracked targets and their clusters
  int num_active = 0;                               // active_targets' length
  std::vector<Vec3f> launch_pad;  // num_agents equal positions: everyone hears everyone
  std::vector<int> slot_cluster;  // cluster of each assignment column
  std::vector<float> cost;        // agents x slots assignment costs
  MinCostAssignment assignment;
  // Contacts and exits detected this step.
  std::vector<char> touching_obstacle, touching_agent, outside;
};

}  // namespace swarm
