#include "world/world.h"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "world/scenario.h"
#include "world/sensing.h"

namespace swarm {
namespace {

constexpr int kAgentGroup = 1 << 6;
constexpr int kObstacleGroup = 1 << 7;
constexpr int kObstacleUser = -2;
constexpr float kTwoPi = 6.283185307179586f;

btVector3 Bt(const Vec3f& v) { return {v.x, v.y, v.z}; }
Vec3f FromBt(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

Vec3f Clamp(const Vec3f& p, const Vec3f& lo, const Vec3f& hi) {
  return {std::clamp(p.x, lo.x, hi.x), std::clamp(p.y, lo.y, hi.y), std::clamp(p.z, lo.z, hi.z)};
}

}  // namespace

// Moves an obstacle or a target along its Motion.
struct World::Mover {
  Motion motion;
  Vec3f start, axis, goal;
  int waypoint = 0, dwell = 0;

  bool moving() const { return motion.pattern() != Motion::STATIC; }
};

struct World::Bullet {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  std::unique_ptr<btSphereShape> agent_shape;
  std::vector<std::unique_ptr<btDefaultMotionState>> agent_states;
  std::vector<std::unique_ptr<btRigidBody>> agents;
  std::vector<std::unique_ptr<btCollisionShape>> obstacle_shapes;
  std::vector<std::unique_ptr<btDefaultMotionState>> obstacle_states;
  std::vector<std::unique_ptr<btRigidBody>> obstacles;

  void ClearObstacles() {
    for (auto& o : obstacles) world.removeRigidBody(o.get());
    obstacles.clear();
    obstacle_states.clear();
    obstacle_shapes.clear();
  }
  ~Bullet() {
    ClearObstacles();
    for (auto& a : agents) world.removeRigidBody(a.get());
  }
};

World::World(const Scenario& scenario, uint64_t seed)
    : scenario_(scenario), seed_(seed), rng_(seed), bullet_(std::make_unique<Bullet>()) {
  num_agents_ = scenario.agents().count();
  obs_size_ = ObservationSize(scenario);
  arena_ = scenario.arena_size();
  dt_ = scenario.physics().time_step();
  radius_ = scenario.agents().radius();
  ds_ = scenario.sensing().safe_distance();
  dc_ = scenario.sensing().comm_radius();
  sensor_range_ = scenario.sensing().sensor_range();
  bins_ = scenario.sensing().histogram_bins();
  tof_count_ = scenario.sensing().tof_sensors();
  neighbours_ = scenario.sensing().nearest_neighbours();
  tof_dirs_ = TofDirections(tof_count_);
  if (scenario.agents().has_spawn_box()) {
    spawn_lo_ = ToVec(scenario.agents().spawn_box().min());
    spawn_hi_ = ToVec(scenario.agents().spawn_box().max());
  } else {
    spawn_lo_ = {0, 0, 0};
    spawn_hi_ = {arena_, arena_, arena_};
  }
  target_lo_ = {0, 0, 0};
  target_hi_ = {arena_, arena_, arena_};
  if (scenario.targets().has_spawn_box()) {
    target_lo_ = ToVec(scenario.targets().spawn_box().min());
    target_hi_ = ToVec(scenario.targets().spawn_box().max());
  }
  grid_ = VoxelGrid(arena_, EffectiveVoxelSize(scenario));
  cost_grid_ = VoxelGrid(arena_, 2 * EffectiveVoxelSize(scenario));

  const int n = num_agents_;
  const int t = scenario.targets().count();
  agent_pos_.resize(n);
  agent_vel_.resize(n);
  target_dir_.resize(n);
  target_dist_.resize(n);
  tof_.resize(static_cast<size_t>(n) * tof_count_);
  agent_target_.assign(n, 0);
  agent_cluster_.assign(n, 0);
  component_.resize(n);
  roots_.resize(n);
  scratch_.resize(std::max(n, t));
  touching_obstacle_.resize(n);
  touching_agent_.resize(n);
  prev_touching_agent_.resize(n);
  outside_.resize(n);
  target_pos_.resize(t);
  target_cluster_.assign(t, 0);
  prev_target_cluster_.assign(t, -1);
  quota_.resize(t);
  slot_cluster_.resize(n);
  cost_.resize(static_cast<size_t>(n) * n);
  nav_fields_.resize(t);
  cost_fields_.resize(t);
  if (scenario.distance() == GEODESIC)
    for (int i = 0; i < t; ++i) nav_fields_[i].Prepare(grid_), cost_fields_[i].Prepare(cost_grid_);
  for (auto* v :
       {&terms_.navigation, &terms_.organisation, &terms_.safety, &terms_.swarm, &terms_.penalty})
    v->assign(n, 0);

  btDiscreteDynamicsWorld& w = bullet_->world;
  w.setGravity({0, 0, -scenario.physics().gravity()});
  bullet_->agent_shape = std::make_unique<btSphereShape>(radius_);
  btVector3 inertia(0, 0, 0);
  const float mass = scenario.agents().mass();
  bullet_->agent_shape->calculateLocalInertia(mass, inertia);
  for (int i = 0; i < n; ++i) {
    btTransform start;
    start.setIdentity();
    bullet_->agent_states.push_back(std::make_unique<btDefaultMotionState>(start));
    btRigidBody::btRigidBodyConstructionInfo info(mass, bullet_->agent_states.back().get(),
                                                  bullet_->agent_shape.get(), inertia);
    auto body = std::make_unique<btRigidBody>(info);
    body->setDamping(scenario.physics().linear_drag(), scenario.physics().angular_drag());
    body->setAngularFactor(0);  // rotation locked
    body->setActivationState(DISABLE_DEACTIVATION);
    body->setUserIndex(i);
    w.addRigidBody(body.get(), kAgentGroup, kAgentGroup | kObstacleGroup);
    bullet_->agents.push_back(std::move(body));
  }
  Reset();
}

World::~World() = default;

void World::BuildObstacles() {
  bullet_->ClearObstacles();
  obstacle_movers_.clear();
  obstacle_geom_.clear();
  grid_.Clear();
  cost_grid_.Clear();
  // Fixed random obstacles are drawn the same at every reset, from the world's seed.
  Rng fixed_rng(seed_ ^ 0x6f627374ULL);
  Rng& rng = scenario_.random_obstacles().fixed() ? fixed_rng : rng_;
  auto add = [&](Shape shape, const Vec3f& center, const Vec3f& size, const Motion& motion) {
    const ShapeGeom g = MakeShape(shape, center, size);
    std::unique_ptr<btCollisionShape> s;
    if (shape == SPHERE)
      s = std::make_unique<btSphereShape>(g.half.x);
    else if (shape == CYLINDER)
      s = std::make_unique<btCylinderShapeZ>(Bt(g.half));
    else
      s = std::make_unique<btBoxShape>(Bt(g.half));
    btTransform tr;
    tr.setIdentity();
    tr.setOrigin(Bt(center));
    bullet_->obstacle_states.push_back(std::make_unique<btDefaultMotionState>(tr));
    btRigidBody::btRigidBodyConstructionInfo info(0, bullet_->obstacle_states.back().get(),
                                                  s.get());
    auto body = std::make_unique<btRigidBody>(info);
    body->setUserIndex(kObstacleUser);
    Mover m{motion, center, Normalized(ToVec(motion.axis())), center};
    if (m.moving()) {
      body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      body->setActivationState(DISABLE_DEACTIVATION);
      if (Norm(m.axis) == 0) m.axis = {1, 0, 0};
    } else {
      grid_.Block(g, radius_);
      cost_grid_.Block(g, radius_);
    }
    bullet_->world.addRigidBody(body.get(), kObstacleGroup, kAgentGroup);
    bullet_->obstacle_shapes.push_back(std::move(s));
    bullet_->obstacles.push_back(std::move(body));
    obstacle_movers_.push_back(m);
    obstacle_geom_.push_back(g);
  };
  for (const Obstacle& o : scenario_.obstacles())
    add(o.shape(), ToVec(o.center()), ToVec(o.size()), o.motion());
  const RandomObstacles& r = scenario_.random_obstacles();
  for (int i = 0; i < r.count(); ++i) {
    const Shape shape = r.shapes_size() == 0 ? BOX : r.shapes(rng.Below(r.shapes_size()));
    Vec3f size{static_cast<float>(rng.Uniform(r.min_size(), r.max_size())),
               static_cast<float>(rng.Uniform(r.min_size(), r.max_size())),
               static_cast<float>(rng.Uniform(r.min_size(), r.max_size()))};
    const Vec3f center{static_cast<float>(rng.Uniform(0, arena_)),
                       static_cast<float>(rng.Uniform(0, arena_)),
                       static_cast<float>(rng.Uniform(0, arena_))};
    Motion motion;
    if (rng.Uniform() < r.moving_fraction()) {
      motion = r.motion();
      if (motion.pattern() == Motion::OSCILLATE && !motion.has_axis()) {
        const Vec3f axis =
            Normalized(Vec3f{static_cast<float>(rng.Normal()), static_cast<float>(rng.Normal()),
                             static_cast<float>(rng.Normal())});
        motion.mutable_axis()->set_x(axis.x);
        motion.mutable_axis()->set_y(axis.y);
        motion.mutable_axis()->set_z(axis.z);
      }
    }
    add(shape, center, size, motion);
  }
}

Vec3f World::RandomFreePosition(const Vec3f& lo, const Vec3f& hi, float clearance,
                                bool check_agents, int skip_agent) {
  Vec3f p;
  for (int attempt = 0; attempt < 500; ++attempt) {
    p = {static_cast<float>(rng_.Uniform(lo.x, hi.x)), static_cast<float>(rng_.Uniform(lo.y, hi.y)),
         static_cast<float>(rng_.Uniform(lo.z, hi.z))};
    bool free = true;
    for (const ShapeGeom& g : obstacle_geom_)
      if (DistanceToShape(g, p) < clearance) {
        free = false;
        break;
      }
    if (free && check_agents)
      for (int a = 0; a < num_agents_ && free; ++a)
        if (a != skip_agent && Distance(agent_pos_[a], p) < 2 * radius_ + 0.1f) free = false;
    if (free) return p;
  }
  ++spawn_failures_;
  return p;
}

void World::PlaceTargets() {
  const Targets& t = scenario_.targets();
  target_movers_.clear();
  targets_.clear();
  for (int i = 0; i < t.count(); ++i) {
    const bool placed = i < t.placed_size();
    const Motion& motion = placed ? t.placed(i).motion() : t.motion();
    Vec3f p;
    if (placed && t.placed(i).has_position())
      p = ToVec(t.placed(i).position());
    else
      p = RandomFreePosition(target_lo_, target_hi_, radius_ + 0.5f, false, -1);
    Mover m{motion, p, Normalized(ToVec(motion.axis())), p};
    if (Norm(m.axis) == 0) m.axis = {1, 0, 0};
    target_movers_.push_back(m);
    targets_.push_back({p});
    target_pos_[i] = p;
  }
}

void World::Reset() {
  step_ = 0;
  BuildObstacles();
  PlaceTargets();
  for (int a = 0; a < num_agents_; ++a) agent_pos_[a] = Vec3f{-1e6f, -1e6f, -1e6f};
  for (int a = 0; a < num_agents_; ++a) {
    agent_pos_[a] = RandomFreePosition(spawn_lo_, spawn_hi_, radius_ + 0.1f, true, a);
    SetAgentPosition(a, agent_pos_[a]);
  }
  std::fill(prev_touching_agent_.begin(), prev_touching_agent_.end(), 0);
  std::fill(prev_target_cluster_.begin(), prev_target_cluster_.end(), -1);
  events_ = {};
  for (GeodesicField& f : nav_fields_) f.Invalidate();
  for (GeodesicField& f : cost_fields_) f.Invalidate();
  AssignIslands(true);
  SenseAll();
  ComputeRewards();
}

void World::SetAgentPosition(int agent, const Vec3f& p) {
  btRigidBody* body = bullet_->agents[agent].get();
  btTransform tr;
  tr.setIdentity();
  tr.setOrigin(Bt(p));
  body->setWorldTransform(tr);
  body->getMotionState()->setWorldTransform(tr);
  body->setLinearVelocity({0, 0, 0});
  body->setAngularVelocity({0, 0, 0});
  body->clearForces();
  agent_pos_[agent] = p;
  agent_vel_[agent] = {};
}

void World::SetTargetPosition(int target, const Vec3f& p) {
  targets_[target].position = p;
  target_pos_[target] = p;
  target_movers_[target].start = p;
  target_movers_[target].goal = p;
}

void World::Sense() {
  AssignIslands(true);
  SenseAll();
  ComputeRewards();
}

void World::MoveTargetsAndObstacles() {
  const float t = step_ * dt_;
  const Vec3f lo{0, 0, 0}, hi{arena_, arena_, arena_};
  auto advance = [&](Mover& m, const Vec3f& current, bool target) -> Vec3f {
    const Motion& mo = m.motion;
    switch (mo.pattern()) {
      case Motion::OSCILLATE:
        return Clamp(
            m.start + m.axis * (mo.amplitude() * std::sin(kTwoPi * t / mo.period() + mo.phase())),
            lo, hi);
      case Motion::WAYPOINTS:
      case Motion::RANDOM_WAYPOINTS: {
        if (m.dwell > 0) {
          --m.dwell;
          return current;
        }
        const Vec3f goal = mo.pattern() == Motion::WAYPOINTS
                               ? ToVec(mo.waypoints(m.waypoint % mo.waypoints_size()))
                               : m.goal;
        const Vec3f d = goal - current;
        const float len = Norm(d), stride = mo.speed() * dt_;
        if (len > stride) return current + d * (stride / len);
        m.dwell = mo.dwell_steps();
        if (mo.pattern() == Motion::WAYPOINTS) {
          ++m.waypoint;
        } else {
          // Next random goal that is reachable in a straight line.
          for (int tries = 0; tries < 20; ++tries) {
            const Vec3f g = RandomFreePosition(lo, hi, radius_ + 0.5f, false, -1);
            if (!target || grid_.LineOfSight(goal, g)) {
              m.goal = g;
              break;
            }
          }
        }
        return goal;
      }
      case Motion::STATIC:
      default:
        return current;
    }
  };
  for (size_t i = 0; i < obstacle_movers_.size(); ++i) {
    Mover& m = obstacle_movers_[i];
    if (!m.moving()) continue;
    obstacle_geom_[i].center = advance(m, obstacle_geom_[i].center, false);
    btTransform tr;
    tr.setIdentity();
    tr.setOrigin(Bt(obstacle_geom_[i].center));
    bullet_->obstacles[i]->getMotionState()->setWorldTransform(tr);
  }
  const RandomTick& tick = scenario_.targets().random_tick();
  for (size_t i = 0; i < targets_.size(); ++i) {
    Vec3f p = advance(target_movers_[i], targets_[i].position, true);
    // Section III.A: the random tick relocates a target every `period` ticks when a uniform
    // draw exceeds the threshold.
    if (tick.enabled() && step_ > 0 && step_ % tick.period() == 0 &&
        rng_.Uniform() > tick.threshold()) {
      p = RandomFreePosition(target_lo_, target_hi_, radius_ + 0.5f, false, -1);
      target_movers_[i].start = p;
      target_movers_[i].goal = p;
    }
    targets_[i].position = p;
    target_pos_[i] = p;
  }
}

GeodesicField& World::Field(int target, bool navigation, float tolerance) {
  const Vec3f goal = target_pos_[target];
  GeodesicField& f = navigation ? nav_fields_[target] : cost_fields_[target];
  if (!f.valid() || Distance(goal, f.source()) > tolerance) {
    f.Start(navigation ? grid_ : cost_grid_, goal);
    ++geodesic_updates_;
  }
  return f;
}

float World::DistanceToTarget(const Vec3f& p, int target, Vec3f* direction) {
  const Vec3f goal = target_pos_[target];
  if (scenario_.distance() == GEODESIC) {
    const auto start = std::chrono::steady_clock::now();
    float d = -1;
    if (!grid_.LineOfSight(p, goal)) {
      // A field whose source is off by less than a voxel, or 10% of the way, still guides.
      const float tolerance = std::max(grid_.voxel(), 0.1f * Distance(p, goal));
      GeodesicField& f = Field(target, true, tolerance);
      d = f.DistanceAt(p);
      if (d >= 0) *direction = f.DirectionAt(p);
    }
    geodesic_seconds_ +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (d >= 0) return d;
  }
  *direction = Normalized(goal - p);
  return Distance(p, goal);
}

float World::CostToTarget(const Vec3f& p, int target) {
  const Vec3f goal = target_pos_[target];
  if (scenario_.distance() == GEODESIC && !cost_grid_.LineOfSight(p, goal)) {
    const float d = Field(target, false, scenario_.islands().cost_staleness())
                        .CostAt(p, scenario_.islands().cost_horizon());
    if (d >= 0) return d;
  }
  return Distance(p, goal);
}

void World::AssignIslands(bool force) {
  const int t = num_targets(), n = num_agents_;
  const auto& isl = scenario_.islands();
  if (!force && step_ % isl.reassign_period() != 0) return;
  const auto start = std::chrono::steady_clock::now();
  num_clusters_ = ClusterTargets(
      t, isl.cluster_distance(), [&](int i, int j) { return CostToTarget(target_pos_[j], i); },
      target_cluster_, scratch_);
  ClusterQuotas(n, target_cluster_, num_clusters_, quota_);
  for (int c = 0, slot = 0; c < num_clusters_; ++c)
    for (int q = 0; q < quota_[c]; ++q) slot_cluster_[slot++] = c;
  // cost_[a * n + slot]: distance from agent a to the nearest target of the slot's cluster.
  float current = 0;
  for (int a = 0; a < n; ++a) {
    float* row = &cost_[static_cast<size_t>(a) * n];
    for (int c = 0; c < num_clusters_; ++c) scratch_[c] = 0;
    for (int s = 0; s < n; ++s) row[s] = -1;
    for (int j = 0; j < t; ++j) {
      const float d = CostToTarget(agent_pos_[a], j);
      for (int s = 0; s < n; ++s)
        if (slot_cluster_[s] == target_cluster_[j] && (row[s] < 0 || d < row[s])) row[s] = d;
    }
    for (int s = 0; s < n; ++s)
      if (slot_cluster_[s] == agent_cluster_[a]) {
        current += row[s];
        break;
      }
  }
  const bool clusters_changed =
      !std::equal(target_cluster_.begin(), target_cluster_.end(), prev_target_cluster_.begin());
  std::span<const int> column = assignment_.Solve(cost_, n);
  float best = 0;
  for (int a = 0; a < n; ++a) best += cost_[static_cast<size_t>(a) * n + column[a]];
  if (clusters_changed || best < (1.0f - isl.hysteresis()) * current) {
    for (int a = 0; a < n; ++a) agent_cluster_[a] = slot_cluster_[column[a]];
    std::copy(target_cluster_.begin(), target_cluster_.end(), prev_target_cluster_.begin());
  }
  // Within its cluster, each agent tracks its nearest target.
  for (int a = 0; a < n; ++a) {
    float best_d = -1;
    for (int j = 0; j < t; ++j) {
      if (target_cluster_[j] != agent_cluster_[a]) continue;
      const float d = CostToTarget(agent_pos_[a], j);
      if (best_d < 0 || d < best_d) best_d = d, agent_target_[a] = j;
    }
  }
  if (scenario_.distance() == GEODESIC)
    geodesic_seconds_ +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void World::SenseAll() {
  const int n = num_agents_;
  btCollisionWorld& cw = bullet_->world;
  for (int a = 0; a < n; ++a) {
    const Vec3f p = agent_pos_[a];
    target_dist_[a] = DistanceToTarget(p, agent_target_[a], &target_dir_[a]);
    const btVector3 from = Bt(p);
    for (int j = 0; j < tof_count_; ++j) {
      const btVector3 to = Bt(p + tof_dirs_[j] * sensor_range_);
      btCollisionWorld::ClosestRayResultCallback hit(from, to);
      hit.m_collisionFilterGroup = kAgentGroup;
      hit.m_collisionFilterMask = kObstacleGroup;
      cw.rayTest(from, to, hit);
      tof_[static_cast<size_t>(a) * tof_count_ + j] =
          hit.hasHit() ? TofReading(hit.m_closestHitFraction * sensor_range_, sensor_range_) : 0;
    }
  }
  // Communication graph components (union-find over pairs within D_c).
  for (int a = 0; a < n; ++a) component_[a] = a;
  auto find = [&](int a) {
    while (component_[a] != a) a = component_[a] = component_[component_[a]];
    return a;
  };
  const float dc2 = dc_ * dc_;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const Vec3f d = agent_pos_[a] - agent_pos_[b];
      if (Dot(d, d) <= dc2) component_[find(a)] = find(b);
    }
  for (int a = 0; a < n; ++a) roots_[a] = find(a);
  for (int a = 0; a < n; ++a) scratch_[a] = -1;
  num_components_ = 0;
  for (int a = 0; a < n; ++a) {
    if (scratch_[roots_[a]] < 0) scratch_[roots_[a]] = num_components_++;
    component_[a] = scratch_[roots_[a]];
  }
}

void World::ComputeRewards() {
  const Rewards& w = scenario_.rewards();
  const RewardParams rp{dc_, ds_};
  for (int a = 0; a < num_agents_; ++a) {
    terms_.navigation[a] = NavigationReward(target_dist_[a], rp);
    terms_.organisation[a] = OrganisationReward(
        agent_pos_, a, rp, w.target_safe_distance() ? &target_pos_[agent_target_[a]] : nullptr);
    terms_.safety[a] = SafetyReward(
        std::span<const float>(tof_).subspan(static_cast<size_t>(a) * tof_count_, tof_count_));
    terms_.swarm[a] = w.navigation_weight() * terms_.navigation[a] +
                      w.organisation_weight() * terms_.organisation[a] +
                      w.safety_weight() * terms_.safety[a];
  }
  terms_.multi_swarm = MultiSwarmReward(terms_.swarm, agent_cluster_, num_clusters_);
}

void World::DetectEvents() {
  const int n = num_agents_;
  std::fill(touching_obstacle_.begin(), touching_obstacle_.end(), 0);
  std::fill(touching_agent_.begin(), touching_agent_.end(), 0);
  btDispatcher* d = bullet_->world.getDispatcher();
  for (int m = 0; m < d->getNumManifolds(); ++m) {
    const btPersistentManifold* mf = d->getManifoldByIndexInternal(m);
    bool touching = false;
    for (int c = 0; c < mf->getNumContacts() && !touching; ++c)
      touching = mf->getContactPoint(c).getDistance() <= 0.01f;
    if (!touching) continue;
    const int ua = mf->getBody0()->getUserIndex(), ub = mf->getBody1()->getUserIndex();
    if (ua >= 0 && ub >= 0) {
      touching_agent_[ua] = touching_agent_[ub] = 1;
    } else if (ua >= 0 || ub >= 0) {
      touching_obstacle_[ua >= 0 ? ua : ub] = 1;
    }
  }
  events_ = {};
  const Rewards& w = scenario_.rewards();
  for (int a = 0; a < n; ++a) {
    const Vec3f p = agent_pos_[a];
    outside_[a] = p.x < 0 || p.y < 0 || p.z < 0 || p.x > arena_ || p.y > arena_ || p.z > arena_;
    const bool new_contact = touching_agent_[a] && !prev_touching_agent_[a];
    events_.obstacle_collisions += touching_obstacle_[a];
    events_.agent_collisions += new_contact;
    events_.exits += outside_[a];
    terms_.penalty[a] = (touching_obstacle_[a] ? w.obstacle_collision_penalty() : 0.0f) +
                        (new_contact ? w.agent_collision_penalty() : 0.0f) +
                        (outside_[a] ? w.out_of_arena_penalty() : 0.0f);
  }
  std::copy(touching_agent_.begin(), touching_agent_.end(), prev_touching_agent_.begin());
}

void World::Respawn(int agent) {
  SetAgentPosition(agent, RandomFreePosition(spawn_lo_, spawn_hi_, radius_ + 0.1f, true, agent));
}

bool World::Step(std::span<const float> actions, std::span<float> obs, std::span<float> rewards) {
  const Agents& ag = scenario_.agents();
  const float vmax = ag.max_speed(), amax = ag.max_acceleration();
  const float inv_tau = 1.0f / ag.velocity_time_constant();
  const float g = scenario_.physics().gravity();
  for (int a = 0; a < num_agents_; ++a) {
    // Eq. 4 through a saturated velocity controller with gravity compensation.
    Vec3f u{actions[3 * a], actions[3 * a + 1], actions[3 * a + 2]};
    for (int k = 0; k < 3; ++k) u[k] = std::isfinite(u[k]) ? std::clamp(u[k], -1.0f, 1.0f) : 0.0f;
    Vec3f acc = (u * vmax - agent_vel_[a]) * inv_tau;
    const float an = Norm(acc);
    if (an > amax) acc = acc * (amax / an);
    acc.z += g;
    bullet_->agents[a]->applyCentralForce(Bt(acc * ag.mass()));
  }
  ++step_;
  MoveTargetsAndObstacles();
  bullet_->world.stepSimulation(dt_, 1, dt_);
  for (int a = 0; a < num_agents_; ++a) {
    const btRigidBody* body = bullet_->agents[a].get();
    agent_pos_[a] = FromBt(body->getWorldTransform().getOrigin());
    agent_vel_[a] = FromBt(body->getLinearVelocity());
  }
  DetectEvents();
  const Rewards& w = scenario_.rewards();
  for (int a = 0; a < num_agents_; ++a) {
    if (outside_[a] || (touching_obstacle_[a] && w.respawn_on_obstacle_collision())) Respawn(a);
  }
  AssignIslands(false);
  SenseAll();
  ComputeRewards();
  for (int a = 0; a < num_agents_; ++a)
    rewards[a] = terms_.swarm[a] + w.multi_swarm_weight() * terms_.multi_swarm + terms_.penalty[a];
  Observe(obs);
  return step_ >= scenario_.episode_steps();
}

void World::Observe(std::span<float> obs) const {
  const HvcParams hp{bins_, dc_, num_agents_ - 1};
  const float inv_vmax = 1.0f / scenario_.agents().max_speed();
  for (int a = 0; a < num_agents_; ++a) {
    float* o = &obs[static_cast<size_t>(a) * obs_size_];
    const Vec3f p = target_dir_[a];
    o[0] = p.x, o[1] = p.y, o[2] = p.z;                                   // Eq. 1
    o[3] = PaperSigmoid(target_dist_[a] / dc_);                           // Eq. 2
    HvcHistogram(agent_pos_, a, hp, std::span<float>(o + 4, 3 * bins_));  // Algorithm 1
    const float* t = &tof_[static_cast<size_t>(a) * tof_count_];
    std::copy(t, t + tof_count_, o + 4 + 3 * bins_);  // Eq. 3
    float* v = o + 4 + 3 * bins_ + tof_count_;
    v[0] = agent_vel_[a].x * inv_vmax, v[1] = agent_vel_[a].y * inv_vmax;
    v[2] = agent_vel_[a].z * inv_vmax;
    NearestOffsets(agent_pos_, a, dc_, std::span<float>(v + 3, 3 * neighbours_));
  }
}

std::vector<World::ObstacleView> World::obstacles() const {
  std::vector<ObstacleView> out;
  for (size_t i = 0; i < obstacle_geom_.size(); ++i)
    out.push_back({obstacle_geom_[i], obstacle_movers_[i].moving()});
  return out;
}

}  // namespace swarm
