#include "world/world.h"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "world/flight_controller.h"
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

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Vec3f Clamp(const Vec3f& p, const Vec3f& lo, const Vec3f& hi) {
  return {std::clamp(p.x, lo.x, hi.x), std::clamp(p.y, lo.y, hi.y), std::clamp(p.z, lo.z, hi.z)};
}

}  // namespace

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
    : model_(scenario),
      seed_(seed),
      state_(model_, seed),
      scratch_(model_),
      bullet_(std::make_unique<Bullet>()),
      tof_sensors_(model_.tof_directions, model_.sensor_range) {
  if (scenario.sensing().tof_sees_arena()) tof_sensors_.SenseArena(model_.arena);
  if (scenario.rewards().safety_range() > 0)
    tof_sensors_.SetSafetyRange(scenario.rewards().safety_range());
  const int n = model_.num_agents;
  btDiscreteDynamicsWorld& w = bullet_->world;
  w.setGravity({0, 0, -scenario.physics().gravity()});
  bullet_->agent_shape = std::make_unique<btSphereShape>(model_.radius);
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
    // No Bullet damping: drag is a force of ApplyForces; angular drag is inert, since
    // rotation is locked.
    body->setAngularFactor(0);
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
  state_.obstacle_movers.clear();
  state_.obstacle_geom.clear();
  state_.obstacle_active.clear();
  // Fixed random obstacles are drawn the same at every reset, from the world's seed.
  Rng fixed_rng(seed_ ^ 0x6f627374ULL);
  Rng& rng = model_.scenario.random_obstacles().fixed() ? fixed_rng : state_.rng;
  auto add = [&](Shape shape, const Vec3f& center, const Vec3f& size, const Motion& motion,
                 bool active) {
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
    // Its index in obstacle_geom: the ToF sensors map broadphase candidates back to shapes.
    body->setUserIndex2(static_cast<int>(state_.obstacle_geom.size()));
    Mover m{motion, center, Normalized(ToVec(motion.axis())), center};
    if (m.moving()) {
      body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      body->setActivationState(DISABLE_DEACTIVATION);
      if (Norm(m.axis) == 0) m.axis = {1, 0, 0};
    }
    if (active) bullet_->world.addRigidBody(body.get(), kObstacleGroup, kAgentGroup);
    bullet_->obstacle_shapes.push_back(std::move(s));
    bullet_->obstacles.push_back(std::move(body));
    state_.obstacle_movers.push_back(m);
    state_.obstacle_geom.push_back(g);
    state_.obstacle_active.push_back(active);
  };
  for (const Obstacle& o : model_.scenario.obstacles())
    add(o.shape(), ToVec(o.center()), ToVec(o.size()), o.motion(), !o.inactive());
  const RandomObstacles& r = model_.scenario.random_obstacles();
  for (int i = 0; i < r.count(); ++i) {
    const Shape shape = r.shapes_size() == 0 ? BOX : r.shapes(rng.Below(r.shapes_size()));
    Vec3f size{static_cast<float>(rng.Uniform(r.min_size(), r.max_size())),
               static_cast<float>(rng.Uniform(r.min_size(), r.max_size())),
               static_cast<float>(rng.Uniform(r.min_size(), r.max_size()))};
    const Vec3f center{static_cast<float>(rng.Uniform(0, model_.arena)),
                       static_cast<float>(rng.Uniform(0, model_.arena)),
                       static_cast<float>(rng.Uniform(0, model_.arena))};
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
    add(shape, center, size, motion, true);
  }
  for (const BoxSpec& b : DrawWalls(model_.scenario, &state_.rng))
    add(BOX, b.center, b.size, Motion(), true);
  BlockStaticObstacles();
}

void World::BlockStaticObstacles() {
  state_.grid.Clear();
  state_.cost_grid.Clear();
  for (size_t i = 0; i < state_.obstacle_geom.size(); ++i) {
    if (!state_.obstacle_active[i] || state_.obstacle_movers[i].moving()) continue;
    state_.grid.Block(state_.obstacle_geom[i], model_.radius);
    state_.cost_grid.Block(state_.obstacle_geom[i], model_.radius);
  }
  for (GeodesicField& f : state_.nav_fields) f.Invalidate();
  for (GeodesicField& f : state_.cost_fields) f.Invalidate();
}

void World::SetObstacleActive(int i, bool active) {
  if (state_.obstacle_active[i] == active) return;
  state_.obstacle_active[i] = active;
  // A moving obstacle starts its motion afresh where it was put in, instead of jumping to
  // where the motion's clock would have taken it.
  if (active) state_.obstacle_movers[i].t0 = state_.step * model_.dt;
  btRigidBody* body = bullet_->obstacles[i].get();
  if (active)
    bullet_->world.addRigidBody(body, kObstacleGroup, kAgentGroup);
  else
    bullet_->world.removeRigidBody(body);
  if (!state_.obstacle_movers[i].moving()) BlockStaticObstacles();
}

Vec3f World::RandomFreePosition(const Vec3f& lo, const Vec3f& hi, float clearance,
                                bool check_agents, int skip_agent) {
  Vec3f p;
  for (int attempt = 0; attempt < 500; ++attempt) {
    p = {static_cast<float>(state_.rng.Uniform(lo.x, hi.x)),
         static_cast<float>(state_.rng.Uniform(lo.y, hi.y)),
         static_cast<float>(state_.rng.Uniform(lo.z, hi.z))};
    bool free = true;
    for (size_t i = 0; i < state_.obstacle_geom.size() && free; ++i)
      free = !state_.obstacle_active[i] || DistanceToShape(state_.obstacle_geom[i], p) >= clearance;
    if (free && check_agents)
      for (int a = 0; a < model_.num_agents && free; ++a)
        if (a != skip_agent && Distance(state_.agent_pos[a], p) < 2 * model_.radius + 0.1f)
          free = false;
    if (free) return p;
  }
  ++state_.spawn_failures;
  return p;
}

void World::PlaceTargets() {
  const Targets& t = model_.scenario.targets();
  state_.target_movers.clear();
  for (int i = 0; i < t.count(); ++i) {
    const bool placed = i < t.placed_size();
    const Motion& motion = placed ? t.placed(i).motion() : t.motion();
    Vec3f p;
    if (placed && t.placed(i).has_position())
      p = ToVec(t.placed(i).position());
    else
      p = RandomFreePosition(model_.target_lo, model_.target_hi, model_.radius + 0.5f, false, -1);
    Mover m{motion, p, Normalized(ToVec(motion.axis())), p};
    if (Norm(m.axis) == 0) m.axis = {1, 0, 0};
    state_.target_movers.push_back(m);
    state_.target_pos[i] = p;
    state_.target_active[i] = !(placed && t.placed(i).inactive());
  }
}

void World::Reset() {
  state_.step = 0;
  state_.gust = {};
  BuildObstacles();
  PlaceTargets();
  for (int a = 0; a < model_.num_agents; ++a) state_.agent_pos[a] = Vec3f{-1e6f, -1e6f, -1e6f};
  for (int a = 0; a < model_.num_agents; ++a) {
    state_.agent_pos[a] =
        RandomFreePosition(model_.spawn_lo, model_.spawn_hi, model_.radius + 0.1f, true, a);
    SetAgentPosition(a, state_.agent_pos[a]);
  }
  std::fill(state_.prev_touching_agent.begin(), state_.prev_touching_agent.end(), 0);
  std::fill(state_.prev_target_cluster.begin(), state_.prev_target_cluster.end(), -1);
  state_.events = {};
  state_.next_event = 0;
  state_.surround_streak = 0;
  state_.islands.Reset(model_.num_agents, model_.num_targets);
  AssignIslands(true, true);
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
  state_.agent_pos[agent] = p;
  state_.agent_vel[agent] = {};
  state_.velocity_integral[agent] = {};  // a new drone's controller starts from rest
}

void World::SetTargetPosition(int target, const Vec3f& p) {
  state_.target_pos[target] = p;
  state_.target_movers[target].start = p;
  state_.target_movers[target].goal = p;
}

void World::Sense() {
  AssignIslands(true, true);
  SenseAll();
  ComputeRewards();
}

void World::MoveTargetsAndObstacles() {
  const float t = state_.step * model_.dt;
  const Vec3f lo{0, 0, 0}, hi{model_.arena, model_.arena, model_.arena};
  auto advance = [&](Mover& m, const Vec3f& current, bool target) -> Vec3f {
    const Motion& mo = m.motion;
    switch (mo.pattern()) {
      case Motion::OSCILLATE:
        return Clamp(m.start + m.axis * (mo.amplitude() *
                                         std::sin(kTwoPi * (t - m.t0) / mo.period() + mo.phase())),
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
        const float len = Norm(d), stride = mo.speed() * model_.dt;
        if (len > stride) return current + d * (stride / len);
        m.dwell = mo.dwell_steps();
        if (mo.pattern() == Motion::WAYPOINTS) {
          ++m.waypoint;
        } else {
          // Next random goal that is reachable in a straight line.
          for (int tries = 0; tries < 20; ++tries) {
            const Vec3f g = RandomFreePosition(lo, hi, model_.radius + 0.5f, false, -1);
            if (!target || state_.grid.LineOfSight(goal, g)) {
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
  for (size_t i = 0; i < state_.obstacle_movers.size(); ++i) {
    Mover& m = state_.obstacle_movers[i];
    if (!m.moving() || !state_.obstacle_active[i]) continue;
    state_.obstacle_geom[i].center = advance(m, state_.obstacle_geom[i].center, false);
    btTransform tr;
    tr.setIdentity();
    tr.setOrigin(Bt(state_.obstacle_geom[i].center));
    bullet_->obstacles[i]->getMotionState()->setWorldTransform(tr);
  }
  const RandomTick& tick = model_.scenario.targets().random_tick();
  for (size_t i = 0; i < state_.target_pos.size(); ++i) {
    if (!state_.target_active[i]) continue;
    Vec3f p = advance(state_.target_movers[i], state_.target_pos[i], true);
    // Section III.A: the random tick relocates a target every `period` ticks when a uniform
    // draw exceeds the threshold.
    if (tick.enabled() && state_.step > 0 && state_.step % tick.period() == 0 &&
        state_.rng.Uniform() > tick.threshold()) {
      p = RandomFreePosition(model_.target_lo, model_.target_hi, model_.radius + 0.5f, false, -1);
      state_.target_movers[i].start = p;
      state_.target_movers[i].goal = p;
    }
    state_.target_pos[i] = p;
  }
}

bool World::EventDue(const Event& e) const {
  return state_.step >= e.step() && state_.surround_streak >= e.surrounded_for();
}

void World::FireEvents() {
  const auto& events = model_.scenario.events();
  while (state_.next_event < events.size() && EventDue(events[state_.next_event])) {
    const Event& e = events[state_.next_event++];
    state_.surround_streak = 0;  // the next event's condition counts from now
    ++state_.events.scheduled;
    const int t = e.target();
    if (e.add_target()) state_.target_active[t] = 1;
    if (e.remove_target()) state_.target_active[t] = 0;
    if (e.has_position() || e.random_position()) {
      SetTargetPosition(t, e.has_position() ? ToVec(e.position())
                                            : RandomFreePosition(model_.target_lo, model_.target_hi,
                                                                 model_.radius + 0.5f, false, -1));
    }
    Mover& m = state_.target_movers[t];
    if (e.has_motion()) {
      m = Mover{e.motion(), state_.target_pos[t], Normalized(ToVec(e.motion().axis())),
                state_.target_pos[t]};
      if (Norm(m.axis) == 0) m.axis = {1, 0, 0};
      m.t0 = state_.step * model_.dt;
    }
    if (e.has_speed()) m.motion.set_speed(e.speed());
    for (int i : e.add_obstacles()) SetObstacleActive(i, true);
    for (int i : e.remove_obstacles()) SetObstacleActive(i, false);
  }
}

SurroundShares World::surround_shares() const {
  int close = 0, far = 0;
  for (int a = 0; a < model_.num_agents; ++a) {
    const float d = Distance(state_.agent_pos[a], state_.target_pos[state_.agent_target[a]]);
    close += d < model_.ds;
    far += d > model_.dc;
  }
  const double n = model_.num_agents;
  return {close / n, (n - close - far) / n, far / n};
}

SurroundShares SurroundSharesOf(const World& world) { return world.surround_shares(); }
double SurroundFraction(const World& world) { return world.surround_shares().surround; }

void World::UpdateSurroundStreak() {
  if (surround_shares().surround >= kSurroundQuorum)
    ++state_.surround_streak;
  else
    state_.surround_streak = 0;
}

GeodesicField& World::Field(int target, bool navigation, float tolerance) {
  const Vec3f goal = state_.target_pos[target];
  GeodesicField& f = navigation ? state_.nav_fields[target] : state_.cost_fields[target];
  if (!f.valid() || Distance(goal, f.source()) > tolerance) {
    f.Start(navigation ? state_.grid : state_.cost_grid, goal);
    ++state_.geodesic_updates;
  }
  return f;
}

float World::DistanceToTarget(const Vec3f& p, int target, Vec3f* direction) {
  const Vec3f goal = state_.target_pos[target];
  if (model_.scenario.distance() == GEODESIC) {
    const auto start = std::chrono::steady_clock::now();
    float d = -1;
    if (!state_.grid.LineOfSight(p, goal)) {
      // A field whose source is off by less than a voxel, or 20% of the way, still guides
      // (10% cost exp6c about a quarter more geodesic time; docs/benchmarks.md, "Forces,
      // events, decentralised islands").
      const float tolerance = std::max(state_.grid.voxel(), 0.2f * Distance(p, goal));
      GeodesicField& f = Field(target, true, tolerance);
      d = f.DistanceAt(p);
      if (d >= 0) *direction = f.DirectionAt(p);
    }
    state_.geodesic_seconds += SecondsSince(start);
    if (d >= 0) return d;
  }
  *direction = Normalized(goal - p);
  return Distance(p, goal);
}

float World::CostToTarget(const Vec3f& p, int target) {
  const Vec3f goal = state_.target_pos[target];
  const float euclidean = Distance(p, goal);
  const float horizon = model_.scenario.islands().cost_horizon();
  // Beyond the horizon the cost is its lower bound, the Euclidean distance: no field, and no
  // line of sight, needed.
  if (model_.scenario.distance() == GEODESIC && euclidean < horizon &&
      !state_.cost_grid.LineOfSight(p, goal)) {
    const float d =
        Field(target, false, model_.scenario.islands().cost_staleness()).CostAt(p, horizon);
    if (d >= 0) return d;
  }
  return euclidean;
}

void World::AssignIslands(bool recluster, bool settle) {
  const auto& isl = model_.scenario.islands();
  const bool period = state_.step % isl.reassign_period() == 0;
  const auto start = std::chrono::steady_clock::now();
  if (recluster || settle || period) ClusterActiveTargets();
  const double solving = isl.assignment() == Islands::CENTRAL
                             ? AssignCentrally(recluster || settle)
                             : AssignDecentrally(recluster, settle);
  if (model_.scenario.distance() == GEODESIC)
    state_.geodesic_seconds += SecondsSince(start) - solving;
}

void World::ClusterActiveTargets() {
  const int t = num_targets();
  // Clusters of the tracked targets; the others are in none (-1).
  int active = 0;
  for (int j = 0; j < t; ++j)
    if (state_.target_active[j]) scratch_.active_targets[active++] = j;
  const std::span<const int> ids(scratch_.active_targets.data(), active);
  const std::span<int> clusters(scratch_.active_cluster.data(), active);
  state_.num_clusters = ClusterTargets(
      active, model_.scenario.islands().cluster_distance(),
      [&](int i, int j) { return CostToTarget(state_.target_pos[ids[j]], ids[i]); }, clusters,
      scratch_.marks);
  std::fill(state_.target_cluster.begin(), state_.target_cluster.end(), -1);
  for (int k = 0; k < active; ++k) state_.target_cluster[ids[k]] = clusters[k];
  scratch_.num_active = active;
}

double World::AssignDecentrally(bool recluster, bool settle) {
  const int t = num_targets(), n = model_.num_agents;
  const auto& isl = model_.scenario.islands();
  // Each agent measures its costs every reassign_period steps, the agents in turn.
  for (int a = 0; a < n; ++a) {
    if (!recluster && !settle && (state_.step + a) % isl.reassign_period() != 0) continue;
    for (int j = 0; j < t; ++j)
      state_.island_cost[static_cast<size_t>(a) * t + j] =
          state_.target_active[j] ? CostToTarget(state_.agent_pos[a], j)
                                  : std::numeric_limits<float>::infinity();  // never read
  }
  const DecentralisedParams params{isl.reassign_period(), isl.hysteresis(), model_.dc};
  // At reset the swarm is on the launch pad, where everyone hears everyone.
  const IslandObservation obs{state_.island_cost, state_.target_cluster, state_.num_clusters,
                              state_.target_active,
                              state_.step == 0 ? scratch_.launch_pad : state_.agent_pos};
  const auto start = std::chrono::steady_clock::now();
  if (settle)
    state_.islands.Settle(params, obs, 50 * isl.reassign_period());
  else
    state_.islands.Step(params, obs);
  const double solving = SecondsSince(start);
  std::copy(state_.islands.agent_target().begin(), state_.islands.agent_target().end(),
            state_.agent_target.begin());
  std::copy(state_.islands.agent_cluster().begin(), state_.islands.agent_cluster().end(),
            state_.agent_cluster.begin());
  return solving;
}

double World::AssignCentrally(bool force) {
  const int t = num_targets(), n = model_.num_agents;
  const auto& isl = model_.scenario.islands();
  if (!force && state_.step % isl.reassign_period() != 0) return 0;
  const std::span<const int> ids(scratch_.active_targets.data(), scratch_.num_active);
  ClusterQuotas(n, std::span<const int>(scratch_.active_cluster.data(), scratch_.num_active),
                state_.num_clusters, scratch_.quota);
  for (int c = 0, slot = 0; c < state_.num_clusters; ++c)
    for (int q = 0; q < scratch_.quota[c]; ++q) scratch_.slot_cluster[slot++] = c;
  // cost[a * n + slot]: distance from agent a to the nearest target of the slot's cluster.
  float current = 0;
  for (int a = 0; a < n; ++a) {
    float* row = &scratch_.cost[static_cast<size_t>(a) * n];
    for (int s = 0; s < n; ++s) row[s] = -1;
    for (int j : ids) {
      const float d = CostToTarget(state_.agent_pos[a], j);
      for (int s = 0; s < n; ++s)
        if (scratch_.slot_cluster[s] == state_.target_cluster[j] && (row[s] < 0 || d < row[s]))
          row[s] = d;
    }
    for (int s = 0; s < n; ++s)
      if (scratch_.slot_cluster[s] == state_.agent_cluster[a]) {
        current += row[s];
        break;
      }
  }
  const bool clusters_changed =
      !std::equal(state_.target_cluster.begin(), state_.target_cluster.end(),
                  state_.prev_target_cluster.begin());
  const auto start = std::chrono::steady_clock::now();
  std::span<const int> column = scratch_.assignment.Solve(scratch_.cost, n);
  const double solving = SecondsSince(start);
  float best = 0;
  for (int a = 0; a < n; ++a) best += scratch_.cost[static_cast<size_t>(a) * n + column[a]];
  if (clusters_changed || best < (1.0f - isl.hysteresis()) * current) {
    for (int a = 0; a < n; ++a) state_.agent_cluster[a] = scratch_.slot_cluster[column[a]];
    std::copy(state_.target_cluster.begin(), state_.target_cluster.end(),
              state_.prev_target_cluster.begin());
  }
  // Within its cluster, each agent tracks its nearest target.
  for (int a = 0; a < n; ++a) {
    float best_d = -1;
    for (int j = 0; j < t; ++j) {
      if (state_.target_cluster[j] != state_.agent_cluster[a]) continue;
      const float d = CostToTarget(state_.agent_pos[a], j);
      if (best_d < 0 || d < best_d) best_d = d, state_.agent_target[a] = j;
    }
  }
  return solving;
}

void World::SenseAll() {
  const int n = model_.num_agents;
  for (int a = 0; a < n; ++a) {
    const Vec3f p = state_.agent_pos[a];
    state_.target_dist[a] = DistanceToTarget(p, state_.agent_target[a], &state_.target_dir[a]);
    // Eq. 3: one broadphase query per agent, exact ray-shape distances to the obstacles'
    // current shapes (Bullet's broadphase AABBs are current after stepSimulation and Reset).
    state_.obstacle_tof_sum[a] = tof_sensors_.Read(bullet_->broadphase, kObstacleGroup,
                                                   state_.obstacle_geom, p, AgentTof(a));
  }
  // Communication graph components (union-find over pairs within D_c).
  for (int a = 0; a < n; ++a) state_.component[a] = a;
  auto find = [&](int a) {
    while (state_.component[a] != a)
      a = state_.component[a] = state_.component[state_.component[a]];
    return a;
  };
  const float dc2 = model_.dc * model_.dc;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const Vec3f d = state_.agent_pos[a] - state_.agent_pos[b];
      if (Dot(d, d) <= dc2) state_.component[find(a)] = find(b);
    }
  for (int a = 0; a < n; ++a) scratch_.roots[a] = find(a);
  for (int a = 0; a < n; ++a) scratch_.marks[a] = -1;
  state_.num_components = 0;
  for (int a = 0; a < n; ++a) {
    if (scratch_.marks[scratch_.roots[a]] < 0)
      scratch_.marks[scratch_.roots[a]] = state_.num_components++;
    state_.component[a] = scratch_.marks[scratch_.roots[a]];
  }
}

void World::ComputeRewards() {
  const Rewards& w = model_.scenario.rewards();
  const RewardParams rp{model_.dc, model_.ds};
  for (int a = 0; a < model_.num_agents; ++a) {
    state_.terms.navigation[a] = NavigationReward(state_.target_dist[a], rp);
    state_.terms.organisation[a] = OrganisationReward(
        state_.agent_pos, a, rp,
        w.target_safe_distance() ? &state_.target_pos[state_.agent_target[a]] : nullptr);
    // The arena's walls are seen but not paid for here: leaving costs out_of_arena_penalty.
    state_.terms.safety[a] = SafetyRewardOfSum(state_.obstacle_tof_sum[a]);
    if (w.closing_weight() > 0)
      state_.terms.closing[a] =
          ClosingDanger(AgentTof(a), tof_sensors_.directions(), tof_sensors_.range(),
                        state_.agent_vel[a], model_.radius, w.closing_horizon());
    state_.terms.swarm[a] = w.navigation_weight() * state_.terms.navigation[a] +
                            w.organisation_weight() * state_.terms.organisation[a] +
                            w.safety_weight() * state_.terms.safety[a];
  }
  state_.terms.multi_swarm =
      MultiSwarmReward(state_.terms.swarm, state_.agent_cluster, state_.num_clusters);
}

void World::DetectEvents() {
  const int n = model_.num_agents;
  std::fill(scratch_.touching_obstacle.begin(), scratch_.touching_obstacle.end(), 0);
  std::fill(scratch_.touching_agent.begin(), scratch_.touching_agent.end(), 0);
  btDispatcher* d = bullet_->world.getDispatcher();
  for (int m = 0; m < d->getNumManifolds(); ++m) {
    const btPersistentManifold* mf = d->getManifoldByIndexInternal(m);
    bool touching = false;
    for (int c = 0; c < mf->getNumContacts() && !touching; ++c)
      touching = mf->getContactPoint(c).getDistance() <= 0.01f;
    if (!touching) continue;
    const int ua = mf->getBody0()->getUserIndex(), ub = mf->getBody1()->getUserIndex();
    if (ua >= 0 && ub >= 0) {
      scratch_.touching_agent[ua] = scratch_.touching_agent[ub] = 1;
    } else if (ua >= 0 || ub >= 0) {
      scratch_.touching_obstacle[ua >= 0 ? ua : ub] = 1;
    }
  }
  const Rewards& w = model_.scenario.rewards();
  for (int a = 0; a < n; ++a) {
    const Vec3f p = state_.agent_pos[a];
    // Written so that a NaN position counts as outside (and is respawned).
    scratch_.outside[a] = !(p.x >= 0 && p.y >= 0 && p.z >= 0 && p.x <= model_.arena &&
                            p.y <= model_.arena && p.z <= model_.arena);
    const bool new_contact = scratch_.touching_agent[a] && !state_.prev_touching_agent[a];
    state_.events.obstacle_collisions += scratch_.touching_obstacle[a];
    state_.events.agent_collisions += new_contact;
    state_.events.exits += scratch_.outside[a];
    state_.terms.penalty[a] =
        (scratch_.touching_obstacle[a] ? w.obstacle_collision_penalty() : 0.0f) +
        (new_contact ? w.agent_collision_penalty() : 0.0f) +
        (scratch_.outside[a] ? w.out_of_arena_penalty() : 0.0f);
  }
  std::copy(scratch_.touching_agent.begin(), scratch_.touching_agent.end(),
            state_.prev_touching_agent.begin());
}

void World::Respawn(int agent) {
  SetAgentPosition(agent, RandomFreePosition(model_.respawn_lo, model_.respawn_hi,
                                             model_.radius + 0.1f, true, agent));
}

void World::ApplyForces(std::span<const float> actions) {
  const FlightController controller(model_.scenario.agents(), model_.dt);
  const float drag = model_.scenario.physics().linear_drag();
  const float mass = model_.scenario.agents().mass();
  const Vec3f air = AirVelocity();
  for (int a = 0; a < model_.num_agents; ++a) {
    const Vec3f u{actions[3 * a], actions[3 * a + 1], actions[3 * a + 2]};
    const Vec3f v = state_.agent_vel[a];
    const Vec3f acc = controller.Thrust(u, v, &state_.velocity_integral[a]) +
                      DragAcceleration(drag, v, air);  // Bullet adds gravity itself
    bullet_->agents[a]->applyCentralForce(Bt(acc * mass));
  }
}

Vec3f World::AirVelocity() const {
  const swarm::Wind& w = model_.scenario.physics().wind();
  return ToVec(w.mean()) + state_.gust;
}

void World::AdvanceGusts() {
  const swarm::Wind& w = model_.scenario.physics().wind();
  if (w.gust_std() <= 0) return;
  // Exact Ornstein-Uhlenbeck update over one step: stationary deviation gust_std.
  const double decay = std::exp(-model_.dt / w.gust_time());
  const double noise = w.gust_std() * std::sqrt(1.0 - decay * decay);
  for (int k = 0; k < 3; ++k)
    state_.gust[k] = static_cast<float>(state_.gust[k] * decay + noise * state_.wind_rng.Normal());
}

bool World::Step(std::span<const float> actions, std::span<float> obs, std::span<float> rewards) {
  ApplyForces(actions);
  AdvanceGusts();
  ++state_.step;
  MoveTargetsAndObstacles();
  state_.events = {};
  FireEvents();
  const bool fired = state_.events.scheduled > 0;
  bullet_->world.stepSimulation(model_.dt, 1, model_.dt);
  for (int a = 0; a < model_.num_agents; ++a) {
    const btRigidBody* body = bullet_->agents[a].get();
    state_.agent_pos[a] = FromBt(body->getWorldTransform().getOrigin());
    state_.agent_vel[a] = FromBt(body->getLinearVelocity());
  }
  DetectEvents();
  const Rewards& w = model_.scenario.rewards();
  for (int a = 0; a < model_.num_agents; ++a) {
    if (scratch_.outside[a] || (scratch_.touching_obstacle[a] && w.respawn_on_obstacle_collision()))
      Respawn(a);
  }
  AssignIslands(fired, false);
  SenseAll();
  ComputeRewards();
  UpdateSurroundStreak();
  for (int a = 0; a < model_.num_agents; ++a)
    rewards[a] = state_.terms.swarm[a] + model_.multi_swarm_weight * state_.terms.multi_swarm +
                 state_.terms.penalty[a] - w.closing_weight() * state_.terms.closing[a];
  Observe(obs);
  return state_.step >= model_.scenario.episode_steps();
}

void World::Observe(std::span<float> obs) const {
  const ObservationLayout& layout = model_.observation;
  const HvcParams hp{model_.bins, model_.dc, model_.num_agents - 1};
  const float inv_vmax = 1.0f / model_.scenario.agents().max_speed();
  for (int a = 0; a < model_.num_agents; ++a) {
    float* o = &obs[static_cast<size_t>(a) * layout.size];
    auto block = [o](const ObservationBlock& b) { return std::span<float>(o + b.offset, b.width); };
    const Vec3f p = state_.target_dir[a];
    const std::span<float> direction = block(layout.direction);
    direction[0] = p.x, direction[1] = p.y, direction[2] = p.z;                   // Eq. 1
    block(layout.distance)[0] = PaperSigmoid(state_.target_dist[a] / model_.dc);  // Eq. 2
    HvcHistogram(state_.agent_pos, a, hp, block(layout.hvc));                     // Algorithm 1
    const std::span<const float> t = AgentTof(a).first(layout.tof.width);
    std::copy(t.begin(), t.end(), block(layout.tof).begin());  // Eq. 3
    const std::span<float> v = block(layout.velocity);
    v[0] = state_.agent_vel[a].x * inv_vmax, v[1] = state_.agent_vel[a].y * inv_vmax;
    v[2] = state_.agent_vel[a].z * inv_vmax;
    NearestOffsets(state_.agent_pos, a, model_.dc, block(layout.neighbours));
  }
}

std::vector<World::ObstacleView> World::obstacles() const {
  std::vector<ObstacleView> out;
  for (size_t i = 0; i < state_.obstacle_geom.size(); ++i)
    out.push_back({state_.obstacle_geom[i], state_.obstacle_movers[i].moving(),
                   static_cast<bool>(state_.obstacle_active[i])});
  return out;
}

}  // namespace swarm
