// One simulated arena: Bullet dynamics, obstacles, targets, sensors, geodesic fields,
// island modelling, scheduled events and the paper's rewards. Step() is allocation-free but
// in a step where a scenario event fires (a new Motion, a body added to Bullet's world). A
// World is a const WorldModel (what the scenario fixes), a WorldState (what changes) and
// Bullet's objects.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "idl/scenario.pb.h"
#include "world/geodesic.h"
#include "world/geometry.h"
#include "world/tof.h"
#include "world/vec.h"
#include "world/world_model.h"
#include "world/world_state.h"

namespace swarm {

// Fractions of agents closer than D_s to their assigned target now, within [D_s, D_c]
// (surrounding it), and farther than D_c.
struct SurroundShares {
  double too_close = 0, surround = 0, too_far = 0;
};
// The swarm "surrounds" when at least this fraction of its agents does (the first surround
// step of the metrics, Event.surrounded_for).
inline constexpr double kSurroundQuorum = 0.8;

class World {
 public:
  // Builds the world; `seed` drives every random choice (obstacles, spawns, targets).
  World(const Scenario& scenario, uint64_t seed);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // New episode: random obstacles (unless fixed), targets and agents redrawn.
  void Reset();
  // Applies one action u in [-1, 1]^3 per agent (num_agents * 3 floats), advances one
  // time step, and writes the next observations (num_agents * obs_size) and rewards
  // (num_agents). Returns true when the episode has reached its length.
  bool Step(std::span<const float> actions, std::span<float> obs, std::span<float> rewards);
  // The current observations, as Step() would write them.
  void Observe(std::span<float> obs) const;

  const WorldModel& model() const { return model_; }
  const WorldState& state() const { return state_; }
  const Scenario& scenario() const { return model_.scenario; }
  int num_agents() const { return model_.num_agents; }
  int num_targets() const { return model_.num_targets; }
  int obs_size() const { return model_.observation.size; }
  int step() const { return state_.step; }

  std::span<const Vec3f> agent_positions() const { return state_.agent_pos; }
  std::span<const Vec3f> agent_velocities() const { return state_.agent_vel; }
  std::span<const Vec3f> target_positions() const { return state_.target_pos; }
  // Whether each target is tracked (targets an event removed, or has not added yet, are not).
  std::span<const uint8_t> target_active() const { return state_.target_active; }
  // Target and cluster each agent is assigned to; cluster of each target.
  std::span<const int> agent_target() const { return state_.agent_target; }
  std::span<const int> agent_cluster() const { return state_.agent_cluster; }
  std::span<const int> target_cluster() const { return state_.target_cluster; }
  int num_clusters() const { return state_.num_clusters; }
  // Distance (geodesic or Euclidean, per the scenario) and unit direction P (Eq. 1) from
  // each agent to its assigned target.
  std::span<const float> target_distance() const { return state_.target_dist; }
  std::span<const Vec3f> target_direction() const { return state_.target_dir; }
  // ToF readings (Eq. 3), num_agents * J, and the sensor directions.
  std::span<const float> tof() const { return state_.tof; }
  std::span<const Vec3f> tof_directions() const { return model_.tof_directions; }
  // Communication graph (edges within D_c): component of each agent, and their number.
  std::span<const int> component() const { return state_.component; }
  int num_components() const { return state_.num_components; }
  const RewardTerms& reward_terms() const { return state_.terms; }
  const StepEvents& events() const { return state_.events; }
  SurroundShares surround_shares() const;
  // The decentralised assignment's state and message counters (Islands.assignment).
  const DecentralisedAssignment& islands() const { return state_.islands; }

  struct ObstacleView {
    ShapeGeom geom;
    bool moving;
    bool active;  // in the world (Obstacle.inactive and events)
  };
  std::vector<ObstacleView> obstacles() const;

  // Seconds spent on geodesic distances (line-of-sight tests and field searches, for
  // navigation, clustering and assignment costs; not the assignment's own solving) since
  // construction, and fields started (for benchmarks).
  double geodesic_seconds() const { return state_.geodesic_seconds; }
  int64_t geodesic_updates() const { return state_.geodesic_updates; }
  // Times the position randomiser found no free spot and used its last candidate.
  int64_t spawn_failures() const { return state_.spawn_failures; }
  const VoxelGrid& grid() const { return state_.grid; }

  // For tests and tools: place an agent (velocity zeroed) or a target by hand, then call
  // Sense() to refresh sensors, assignment and rewards without stepping.
  void SetAgentPosition(int agent, const Vec3f& p);
  void SetTargetPosition(int target, const Vec3f& p);
  void Sense();

 private:
  struct Bullet;

  void BuildObstacles();
  void PlaceTargets();
  Vec3f RandomFreePosition(const Vec3f& lo, const Vec3f& hi, float clearance, bool check_agents,
                           int skip_agent);
  void MoveTargetsAndObstacles();
  // The target's navigation or cost field, restarted first if the target has moved more
  // than `tolerance` from the field's source.
  GeodesicField& Field(int target, bool navigation, float tolerance);
  float DistanceToTarget(const Vec3f& p, int target, Vec3f* direction);
  float CostToTarget(const Vec3f& p, int target);
  // Island modelling. `recluster`: clusters and every agent's costs now (an event fired);
  // `settle`: the decentralised swarm gossips until it agrees (reset, Sense()).
  void AssignIslands(bool recluster, bool settle);
  void ClusterActiveTargets();
  // Each returns the seconds spent solving (not in geodesic costs).
  double AssignCentrally(bool force);
  double AssignDecentrally(bool recluster, bool settle);
  void SenseAll();
  // Agent a's J ToF readings (Eq. 3), its row of state_.tof.
  std::span<float> AgentTof(int a) {
    return std::span<float>(state_.tof)
        .subspan(static_cast<size_t>(a) * model_.tof_count, model_.tof_count);
  }
  std::span<const float> AgentTof(int a) const { return const_cast<World*>(this)->AgentTof(a); }
  void ComputeRewards();
  void DetectEvents();
  void Respawn(int agent);
  // Blocks the grids' voxels of the active static obstacles; invalidates the fields.
  void BlockStaticObstacles();
  void SetObstacleActive(int obstacle, bool active);
  // Scenario events (Scenario.events): whether one is due, firing those due, and the
  // surround streak their `surrounded_for` counts.
  bool EventDue(const Event& event) const;
  void FireEvents();
  void UpdateSurroundStreak();
  // Thrust of each agent's velocity controller for `actions`, and drag, as Bullet forces.
  void ApplyForces(std::span<const float> actions);
  // The air's velocity: the wind's mean plus the gusts.
  Vec3f AirVelocity() const;
  void AdvanceGusts();

  const WorldModel model_;
  const uint64_t seed_;  // fixed random obstacles are redrawn from it at every reset
  WorldState state_;
  WorldScratch scratch_;
  std::unique_ptr<Bullet> bullet_;
  TofSensors tof_sensors_;  // Eq. 3's rays and their candidate buffer
};

// world.surround_shares(), and its surround fraction.
SurroundShares SurroundSharesOf(const World& world);
double SurroundFraction(const World& world);

}  // namespace swarm
