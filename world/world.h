// One simulated arena: Bullet dynamics, obstacles, targets, sensors, geodesic fields,
// island modelling and the paper's rewards. Step() is allocation-free.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "common/rng.h"
#include "idl/scenario.pb.h"
#include "world/geodesic.h"
#include "world/geometry.h"
#include "world/islands.h"
#include "world/vec.h"

namespace swarm {

// Per-agent reward terms of the last step (Eqs. 5-9 and the penalties).
struct RewardTerms {
  std::vector<float> navigation;    // Rn, Eq. 5
  std::vector<float> organisation;  // Ro, Eq. 6
  std::vector<float> safety;        // Rs, Eq. 7
  std::vector<float> swarm;         // RS, Eq. 8 (weighted)
  std::vector<float> penalty;       // collisions and exits
  float multi_swarm = 0;            // Rms, Eq. 9
};

// Events of the last step.
struct StepEvents {
  int obstacle_collisions = 0;  // agents that touched an obstacle
  int agent_collisions = 0;     // agents that started touching another agent
  int exits = 0;                // agents that left the arena
};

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

  const Scenario& scenario() const { return scenario_; }
  int num_agents() const { return num_agents_; }
  int num_targets() const { return static_cast<int>(targets_.size()); }
  int obs_size() const { return obs_size_; }
  int step() const { return step_; }

  std::span<const Vec3f> agent_positions() const { return agent_pos_; }
  std::span<const Vec3f> agent_velocities() const { return agent_vel_; }
  std::span<const Vec3f> target_positions() const { return target_pos_; }
  // Target and cluster each agent is assigned to; cluster of each target.
  std::span<const int> agent_target() const { return agent_target_; }
  std::span<const int> agent_cluster() const { return agent_cluster_; }
  std::span<const int> target_cluster() const { return target_cluster_; }
  int num_clusters() const { return num_clusters_; }
  // Distance (geodesic or Euclidean, per the scenario) and unit direction P (Eq. 1) from
  // each agent to its assigned target.
  std::span<const float> target_distance() const { return target_dist_; }
  std::span<const Vec3f> target_direction() const { return target_dir_; }
  // ToF readings (Eq. 3), num_agents * J, and the sensor directions.
  std::span<const float> tof() const { return tof_; }
  std::span<const Vec3f> tof_directions() const { return tof_dirs_; }
  // Communication graph (edges within D_c): component of each agent, and their number.
  std::span<const int> component() const { return component_; }
  int num_components() const { return num_components_; }
  const RewardTerms& reward_terms() const { return terms_; }
  const StepEvents& events() const { return events_; }

  struct ObstacleView {
    ShapeGeom geom;
    bool moving;
  };
  std::vector<ObstacleView> obstacles() const;

  // Seconds spent on geodesic distances (line-of-sight tests, field searches and the
  // assignment that uses them) since construction, and fields started (for benchmarks).
  double geodesic_seconds() const { return geodesic_seconds_; }
  int64_t geodesic_updates() const { return geodesic_updates_; }
  // Times the position randomiser found no free spot and used its last candidate.
  int64_t spawn_failures() const { return spawn_failures_; }
  const VoxelGrid& grid() const { return grid_; }

  // For tests and tools: place an agent (velocity zeroed) or a target by hand, then call
  // Sense() to refresh sensors, assignment and rewards without stepping.
  void SetAgentPosition(int agent, const Vec3f& p);
  void SetTargetPosition(int target, const Vec3f& p);
  void Sense();

 private:
  struct Mover;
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
  void AssignIslands(bool force);
  void SenseAll();
  void ComputeRewards();
  void DetectEvents();
  void Respawn(int agent);

  Scenario scenario_;
  uint64_t seed_;
  Rng rng_;
  int num_agents_ = 0;
  int obs_size_ = 0;
  int step_ = 0;
  float arena_ = 0, dt_ = 0, radius_ = 0, ds_ = 0, dc_ = 0, sensor_range_ = 0;
  int bins_ = 0, tof_count_ = 0, neighbours_ = 0;
  Vec3f spawn_lo_, spawn_hi_, target_lo_, target_hi_;

  std::unique_ptr<Bullet> bullet_;
  std::vector<Mover> obstacle_movers_;  // one per obstacle (STATIC for static ones)
  std::vector<ShapeGeom> obstacle_geom_;
  std::vector<Mover> target_movers_;
  struct TargetSlot {
    Vec3f position;
  };
  std::vector<TargetSlot> targets_;

  VoxelGrid grid_;
  VoxelGrid cost_grid_;  // voxels twice as large, for assignment costs
  std::vector<GeodesicField> nav_fields_, cost_fields_;
  double geodesic_seconds_ = 0;
  int64_t geodesic_updates_ = 0;
  int64_t spawn_failures_ = 0;

  std::vector<Vec3f> agent_pos_, agent_vel_, target_pos_, target_dir_, tof_dirs_;
  std::vector<float> target_dist_, tof_, cost_;
  std::vector<int> agent_target_, agent_cluster_, target_cluster_, prev_target_cluster_;
  std::vector<int> component_, roots_, scratch_, quota_, slot_cluster_;
  std::vector<char> touching_obstacle_, touching_agent_, prev_touching_agent_, outside_;
  int num_clusters_ = 0, num_components_ = 0;
  MinCostAssignment assignment_;
  RewardTerms terms_;
  StepEvents events_;
};

}  // namespace swarm
