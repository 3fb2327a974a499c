#include "world/scenario.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "world/geodesic.h"
#include "world/geometry.h"
#include "world/sensing.h"
#include "world/world_model.h"

namespace swarm {
namespace {

class Checker : public FieldChecker {
 public:
  explicit Checker(const TextProtoFile* file) : FieldChecker(file, "scenario") {}
  void Inside(const std::string& path, const Vec3& p, float arena) const {
    InRange(path + ".x", p.x(), 0, arena);
    InRange(path + ".y", p.y(), 0, arena);
    InRange(path + ".z", p.z(), 0, arena);
  }
  // A spawn box `path` (agents.spawn_box, targets.spawn_box): inside the arena, min <= max.
  void CheckSpawnBox(const std::string& path, const Box& box, float arena) const {
    Inside(path + ".min", box.min(), arena);
    Inside(path + ".max", box.max(), arena);
    for (const char* k : {"x", "y", "z"}) {
      const int i = k[0] - 'x';
      if (ToVec(box.min())[i] > ToVec(box.max())[i])
        Fail(path + ".max." + k, "must be >= " + path + ".min." + k);
    }
  }
  // A range given by two fields `prefix`min_`name` and `prefix`max_`name`: min <= max.
  void Ordered(const std::string& prefix, const std::string& name, float min, float max) const {
    if (!(max >= min))  // NaN fails too
      Fail(prefix + "max_" + name,
           "must be >= " + prefix + "min_" + name + " (" + Str(min) + "), got " + Str(max));
  }
  void CheckMotion(const std::string& path, const Motion& m, float arena) const {
    if (m.pattern() == Motion::STATIC) return;
    Positive(path + ".speed", m.speed());
    if (m.pattern() == Motion::OSCILLATE) Positive(path + ".period", m.period());
    NonNegative(path + ".dwell_steps", m.dwell_steps());
    if (m.pattern() == Motion::WAYPOINTS && m.waypoints_size() == 0)
      Fail(path + ".waypoints", "pattern WAYPOINTS needs at least one waypoint");
    for (int i = 0; i < m.waypoints_size(); ++i)
      Inside(path + ".waypoints[" + std::to_string(i) + "]", m.waypoints(i), arena);
  }
};

void CheckPhysics(const Checker& c, const Physics& p) {
  c.Positive("physics.time_step", p.time_step());
  c.NonNegative("physics.gravity", p.gravity());
  c.NonNegative("physics.linear_drag", p.linear_drag());
  if (p.linear_drag() * p.time_step() >= 1)
    c.Fail("physics.linear_drag", "must be below 1 / time_step (" +
                                      Checker::Str(1 / p.time_step()) + "), got " +
                                      Checker::Str(p.linear_drag()));
  c.NonNegative("physics.angular_drag", p.angular_drag());
  const Wind& w = p.wind();
  for (const char* k : {"x", "y", "z"})
    c.InRange(std::string("physics.wind.mean.") + k, ToVec(w.mean())[k[0] - 'x'], -1e4, 1e4);
  c.InRange("physics.wind.gust_std", w.gust_std(), 0, 1e4);
  c.InRange("physics.wind.gust_time", w.gust_time(), 1e-6, 1e6);
  const bool windy = Norm(ToVec(w.mean())) > 0 || w.gust_std() > 0;
  if (windy && p.linear_drag() <= 0)
    c.Fail("physics.wind", "acts through the drag: set physics.linear_drag above 0");
}

void CheckAgents(const Checker& c, const Agents& a, float arena) {
  c.InRange("agents.count", a.count(), 1, 4096);
  c.Positive("agents.radius", a.radius());
  c.Positive("agents.mass", a.mass());
  c.Positive("agents.max_speed", a.max_speed());
  c.Positive("agents.max_acceleration", a.max_acceleration());
  c.Positive("agents.velocity_time_constant", a.velocity_time_constant());
  c.NonNegative("agents.integral_time", a.integral_time());
  if (a.has_spawn_box()) c.CheckSpawnBox("agents.spawn_box", a.spawn_box(), arena);
  if (a.has_respawn_box()) c.CheckSpawnBox("agents.respawn_box", a.respawn_box(), arena);
}

void CheckSensing(const Checker& c, const Sensing& sen) {
  c.Positive("sensing.safe_distance", sen.safe_distance());
  c.Positive("sensing.comm_radius", sen.comm_radius());
  if (sen.comm_radius() <= sen.safe_distance())
    c.Fail("sensing.comm_radius", "must exceed sensing.safe_distance (" +
                                      Checker::Str(sen.safe_distance()) + "), got " +
                                      Checker::Str(sen.comm_radius()));
  c.InRange("sensing.histogram_bins", sen.histogram_bins(), 1, 1024);
  c.InRange("sensing.tof_sensors", sen.tof_sensors(), 0, 1024);
  c.InRange("sensing.nearest_neighbours", sen.nearest_neighbours(), 0, kMaxNearestNeighbours);
  c.Positive("sensing.sensor_range", sen.sensor_range());
}

void CheckObstacle(const Checker& c, const std::string& path, const Obstacle& o, float arena) {
  if (!o.has_size()) c.Fail(path + ".size", "is required");
  c.Positive(path + ".size.x", o.size().x());
  if (o.shape() != SPHERE) c.Positive(path + ".size.z", o.size().z());
  if (o.shape() == BOX) c.Positive(path + ".size.y", o.size().y());
  c.Inside(path + ".center", o.center(), arena);
  c.CheckMotion(path + ".motion", o.motion(), arena);
}

void CheckRandomObstacles(const Checker& c, const RandomObstacles& r, float arena) {
  // Bounded: each is a Bullet body placed by rejection sampling (10 000 took over 30 s).
  c.InRange("random_obstacles.count", r.count(), 0, 1000);
  c.Positive("random_obstacles.min_size", r.min_size());
  if (r.count() > 0) c.InRange("random_obstacles.max_size", r.max_size(), 0, arena);
  c.Ordered("random_obstacles.", "size", r.min_size(), r.max_size());
  c.InRange("random_obstacles.moving_fraction", r.moving_fraction(), 0, 1);
  c.CheckMotion("random_obstacles.motion", r.motion(), arena);
}

void CheckRandomWalls(const Checker& c, const Scenario& s) {
  const RandomWalls& w = s.random_walls();
  const float arena = s.arena_size();
  c.InRange("random_walls.count", w.count(), 0, 200);  // 1000 took 3 s a reset
  if (w.count() == 0) return;
  c.InRange("random_walls.thickness", w.thickness(), 0, arena);
  c.Positive("random_walls.thickness", w.thickness());
  for (const auto& [name, has] : {std::pair{"min_position", w.has_min_position()},
                                  std::pair{"max_position", w.has_max_position()}})
    if (!has) c.Fail(std::string("random_walls.") + name, "is required when count > 0");
  c.InRange("random_walls.min_position", w.min_position(), 0, arena);
  c.InRange("random_walls.max_position", w.max_position(), 0, arena);
  c.Ordered("random_walls.", "position", w.min_position(), w.max_position());
  // The opening must let a drone through.
  const float diameter = 2 * s.agents().radius();
  if (!(w.min_opening() > diameter))
    c.Fail("random_walls.min_opening", "must exceed a drone's diameter (" + Checker::Str(diameter) +
                                           "), got " + Checker::Str(w.min_opening()));
  c.InRange("random_walls.max_opening", w.max_opening(), 0, arena);
  c.Ordered("random_walls.", "opening", w.min_opening(), w.max_opening());
  c.InRange("random_walls.min_opening_center", w.min_opening_center(), 0, arena);
  if (w.has_max_opening_center()) {
    c.InRange("random_walls.max_opening_center", w.max_opening_center(), 0, arena);
    c.Ordered("random_walls.", "opening_center", w.min_opening_center(), w.max_opening_center());
  }
}

// A target's position `path`: inside the arena and outside every static explicit obstacle
// that is in the world (`in_world`: one flag per obstacle; empty: every one).
void CheckTargetPosition(const Checker& c, const Scenario& s, const std::string& path,
                         const Vec3& position, const std::vector<char>& in_world) {
  c.Inside(path, position, s.arena_size());
  for (int j = 0; j < s.obstacles_size(); ++j) {
    const Obstacle& o = s.obstacles(j);
    if (o.motion().pattern() != Motion::STATIC || (!in_world.empty() && !in_world[j])) continue;
    const ShapeGeom g = MakeShape(o.shape(), ToVec(o.center()), ToVec(o.size()));
    if (DistanceToShape(g, ToVec(position)) <= 0)
      c.Fail(path, "lies inside obstacles[" + std::to_string(j) + "]");
  }
}

// targets.placed[i]: its motion, and its position inside the arena and outside every static
// explicit obstacle.
void CheckPlacedTarget(const Checker& c, const Scenario& s, int i) {
  const std::string path = "targets.placed[" + std::to_string(i) + "]";
  const Target& tg = s.targets().placed(i);
  c.CheckMotion(path + ".motion", tg.motion(), s.arena_size());
  if (tg.has_position()) CheckTargetPosition(c, s, path + ".position", tg.position(), {});
}

void CheckTargets(const Checker& c, const Scenario& s) {
  const Targets& t = s.targets();
  const float arena = s.arena_size();
  c.InRange("targets.count", t.count(), 1, 256);
  if (t.placed_size() > t.count())
    c.Fail("targets.count", "is " + std::to_string(t.count()) + " but " +
                                std::to_string(t.placed_size()) + " targets are placed");
  c.CheckMotion("targets.motion", t.motion(), arena);
  if (t.has_spawn_box()) c.CheckSpawnBox("targets.spawn_box", t.spawn_box(), arena);
  if (t.random_tick().enabled()) {
    c.Positive("targets.random_tick.period", t.random_tick().period());
    c.InRange("targets.random_tick.threshold", t.random_tick().threshold(), 0, 1);
  }
  for (int i = 0; i < t.placed_size(); ++i) CheckPlacedTarget(c, s, i);
}

// events[i]: indices in range, one change of tracking per event, and at least one target
// tracked at every moment.
void CheckEvents(const Checker& c, const Scenario& s) {
  std::vector<char> tracked(s.targets().count(), 1);
  for (int i = 0; i < s.targets().placed_size(); ++i)
    tracked[i] = !s.targets().placed(i).inactive();
  auto count = [&tracked] { return std::count(tracked.begin(), tracked.end(), 1); };
  std::vector<char> in_world(s.obstacles_size());
  for (int j = 0; j < s.obstacles_size(); ++j) in_world[j] = !s.obstacles(j).inactive();
  if (count() == 0)
    c.Fail("targets.placed", "every target is inactive; at least one must be tracked");
  for (int i = 0; i < s.events_size(); ++i) {
    const Event& e = s.events(i);
    const std::string path = "events[" + std::to_string(i) + "]";
    c.NonNegative(path + ".step", e.step());
    c.NonNegative(path + ".surrounded_for", e.surrounded_for());
    c.InRange(path + ".target", e.target(), 0, s.targets().count() - 1);
    if (e.add_target() && e.remove_target())
      c.Fail(path + ".remove_target", "an event either adds or removes its target");
    if (e.has_position() && e.random_position())
      c.Fail(path + ".random_position", "an event relocates to a position or at random, not both");
    if (e.has_motion()) c.CheckMotion(path + ".motion", e.motion(), s.arena_size());
    if (e.has_speed()) c.Positive(path + ".speed", e.speed());
    for (int k = 0; k < e.add_obstacles_size(); ++k)
      c.InRange(path + ".add_obstacles[" + std::to_string(k) + "]", e.add_obstacles(k), 0,
                s.obstacles_size() - 1);
    for (int k = 0; k < e.remove_obstacles_size(); ++k)
      c.InRange(path + ".remove_obstacles[" + std::to_string(k) + "]", e.remove_obstacles(k), 0,
                s.obstacles_size() - 1);
    // A new position is checked against the obstacles in the world once the event has acted.
    for (int k : e.add_obstacles()) in_world[k] = 1;
    for (int k : e.remove_obstacles()) in_world[k] = 0;
    if (e.has_position()) CheckTargetPosition(c, s, path + ".position", e.position(), in_world);
    if (e.add_target()) tracked[e.target()] = 1;
    if (e.remove_target()) tracked[e.target()] = 0;
    if (count() == 0) c.Fail(path + ".remove_target", "removes the last tracked target");
  }
}

void CheckVoxels(const Checker& c, const Scenario& s) {
  c.NonNegative("voxel_size", s.voxel_size());
  const float arena = s.arena_size(), voxel = EffectiveVoxelSize(s);
  if (arena / voxel > 400)
    c.Fail("voxel_size", "gives " + Checker::Str(std::ceil(arena / voxel)) +
                             " voxels per axis; at most 400 are allowed");
}

void CheckIslands(const Checker& c, const Islands& isl, int agents) {
  // The decentralised protocol keeps an N x N table per agent pair and merges in O(N^3) a
  // step: fine for swarms of tens, not for thousands.
  // The central min-cost assignment is O(N^3) at each reset: 512 agents take about 17 s.
  if (isl.assignment() == Islands::CENTRAL && agents > kMaxCentralAgents)
    c.Fail("agents.count", std::to_string(agents) + " agents: the central assignment " +
                               "handles at most " + std::to_string(kMaxCentralAgents));
  if (isl.assignment() == Islands::DECENTRALISED && agents > kMaxDecentralisedAgents)
    c.Fail("agents.count", std::to_string(agents) + " agents: the decentralised assignment " +
                               "handles at most " + std::to_string(kMaxDecentralisedAgents) +
                               "; set islands { assignment: CENTRAL }");
  c.Positive("islands.cluster_distance", isl.cluster_distance());
  // Bounded: a reset settles the assignment over this many steps (2^30 overflowed).
  c.InRange("islands.reassign_period", isl.reassign_period(), 1, 10000);
  c.InRange("islands.hysteresis", isl.hysteresis(), 0, 1);
  c.NonNegative("islands.cost_staleness", isl.cost_staleness());
  if (isl.cost_horizon() <= isl.cluster_distance())
    c.Fail("islands.cost_horizon", "must exceed islands.cluster_distance (" +
                                       Checker::Str(isl.cluster_distance()) + "), got " +
                                       Checker::Str(isl.cost_horizon()));
}

// Free space: the explicit static obstacles, inflated by the drone radius, must leave room
// for every agent (one drone-diameter cube each) inside the spawn region.
void CheckFreeSpace(const Checker& c, const Scenario& s) {
  const Agents& a = s.agents();
  const float arena = s.arena_size(), voxel = EffectiveVoxelSize(s);
  VoxelGrid grid(arena, voxel);
  for (const Obstacle& o : s.obstacles())
    if (o.motion().pattern() == Motion::STATIC)
      grid.Block(MakeShape(o.shape(), ToVec(o.center()), ToVec(o.size())), a.radius());
  const Vec3f lo = a.has_spawn_box() ? ToVec(a.spawn_box().min()) : Vec3f{};
  const Vec3f hi = a.has_spawn_box() ? ToVec(a.spawn_box().max()) : Vec3f{arena, arena, arena};
  int64_t free_voxels = 0;
  for (int v = 0; v < grid.size(); ++v) {
    if (grid.blocked(v)) continue;
    const Vec3f p = grid.CenterOf(v);
    if (p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z)
      ++free_voxels;
  }
  const double free_volume = free_voxels * std::pow(voxel, 3.0);
  const double needed = a.count() * std::pow(2.0 * a.radius(), 3.0);
  if (free_volume < needed)
    c.Fail("agents.count", std::to_string(a.count()) + " agents need " + Checker::Str(needed) +
                               " units^3 of free space but the spawn region has " +
                               Checker::Str(free_volume));
}

// A stage (from_progress, until_progress) where only a mixture member may have one; `prefix`
// names where `s` sits ("" or "training.").
void CheckNoStage(const Checker& c, const std::string& prefix, const Scenario& s) {
  if (s.has_from_progress() || s.has_until_progress())
    c.Fail(prefix + (s.has_from_progress() ? "from_progress" : "until_progress"),
           "only a mixture member has a stage");
}

// `trained`, what training flies as `path` makes it, must itself be valid and observe what
// the scenario `s` observes.
void CheckTrained(const Checker& c, const std::string& path, const Scenario& s, Scenario trained) {
  trained.clear_mixture();  // each member is checked on its own
  trained.clear_from_progress(), trained.clear_until_progress();  // CheckMixture's
  try {
    ValidateScenario(trained, nullptr);
  } catch (const ConfigError& e) {
    c.Fail(path, std::string("the scenario as trained is not valid: ") + e.what());
  }
  const ObservationLayout want(s), got(trained);
  for (const ObservationBlockInfo& b : kObservationBlocks)
    if ((want.*b.block).width != (got.*b.block).width)
      c.Fail(path, std::string("changes the observation's layout: the ") + b.name + " block is " +
                       std::to_string((want.*b.block).width) + " floats wide, " +
                       std::to_string((got.*b.block).width) + " as trained");
}

void CheckTraining(const Checker& c, const Scenario& s) {
  if (s.training().has_training()) c.Fail("training.training", "a training overlay holds no other");
  if (s.training().mixture_size() > 0)
    c.Fail("training.mixture", "give the mixture in the scenario, not in its training overlay");
  CheckNoStage(c, "training.", s.training());
  CheckTrained(c, "training", s, TrainingScenario(s));
}

// Every member of the training mixture as trained: valid, the observation's layout and the
// agent count kept (an actor's worlds step as one batch).
void CheckMixture(const Checker& c, const Scenario& s) {
  const Scenario trained = TrainingScenario(s);
  const std::vector<Scenario> members = MixtureMembers(trained);
  const int count = trained.agents().count();
  for (int i = 0; i < s.mixture_size(); ++i) {
    const std::string path = "mixture[" + std::to_string(i) + "]";
    if (s.mixture(i).has_training() || s.mixture(i).mixture_size() > 0)
      c.Fail(path, "a mixture member holds no training overlay or mixture of its own");
    CheckTrained(c, path, s, members[i]);
    if (members[i].agents().count() != count)
      c.Fail(path + ".agents.count", "must keep the " + std::to_string(count) +
                                         " agents (an actor's worlds step as one batch), got " +
                                         std::to_string(members[i].agents().count()));
    c.InRange(path + ".from_progress", s.mixture(i).from_progress(), 0, 1);
    c.InRange(path + ".until_progress", s.mixture(i).until_progress(), 0, 1);
    if (!(s.mixture(i).from_progress() < s.mixture(i).until_progress()))
      c.Fail(path + ".until_progress",
             "must be above from_progress (" + Checker::Str(s.mixture(i).from_progress()) + ")");
  }
  // Some member at every progress: at 0 and wherever a stage ends.
  if (MixtureStage(members, 0).empty())
    c.Fail("mixture[0].from_progress", "no member is drawn at progress 0");
  for (int i = 0; i < s.mixture_size(); ++i) {
    const float end = s.mixture(i).until_progress();
    if (end < 1 && MixtureStage(members, end).empty())
      c.Fail("mixture[" + std::to_string(i) + "].until_progress",
             "no member is drawn from progress " + Checker::Str(end) +
                 " on (each member's [from_progress, until_progress))");
  }
}

}  // namespace

float EffectiveVoxelSize(const Scenario& s) {
  return s.voxel_size() > 0 ? s.voxel_size() : s.arena_size() / 50.0f;
}

int ObservationSize(const Scenario& s) { return ObservationLayout(s).size; }

Scenario LoadScenario(const std::string& path) {
  return LoadValidated<Scenario>(path, ValidateScenario);
}

void ValidateScenario(const Scenario& s, const TextProtoFile* file) {
  const Checker c(file);
  c.AllFinite(s);
  CheckNoStage(c, "", s);
  const float arena = s.arena_size();
  // At most 10 000: beyond 1e20 distances overflowed to inf in the metrics.
  c.InRange("arena_size", arena, 1e-3, 10000);
  CheckPhysics(c, s.physics());
  CheckAgents(c, s.agents(), arena);
  CheckSensing(c, s.sensing());
  for (int i = 0; i < s.obstacles_size(); ++i)
    CheckObstacle(c, "obstacles[" + std::to_string(i) + "]", s.obstacles(i), arena);
  CheckRandomObstacles(c, s.random_obstacles(), arena);
  CheckRandomWalls(c, s);
  CheckTargets(c, s);
  CheckEvents(c, s);
  // Bounded: metrics and replays hold an episode's steps (2e9 of them aborted on bad_alloc).
  c.InRange("episode_steps", s.episode_steps(), 1, 1000000);
  CheckVoxels(c, s);
  CheckIslands(c, s.islands(), s.agents().count());
  c.NonNegative("rewards.multi_swarm_weight", s.rewards().multi_swarm_weight());
  c.InRange("rewards.safety_range", s.rewards().safety_range(), 0, s.sensing().sensor_range());
  c.InRange("rewards.closing_weight", s.rewards().closing_weight(), 0, 100);
  c.Positive("rewards.closing_horizon", s.rewards().closing_horizon());
  CheckFreeSpace(c, s);
  if (s.has_training()) CheckTraining(c, s);
  if (s.mixture_size() > 0) CheckMixture(c, s);
}

std::vector<BoxSpec> DrawWalls(const Scenario& s, Rng* rng) {
  const RandomWalls& w = s.random_walls();
  const float arena = s.arena_size();
  auto uniform = [rng](float lo, float hi) { return static_cast<float>(rng->Uniform(lo, hi)); };
  std::vector<BoxSpec> boxes;
  for (int i = 0; i < w.count(); ++i) {
    const float x = uniform(w.min_position(), w.max_position());
    const float wy = uniform(w.min_opening(), w.max_opening());
    const float wz = w.square_opening() ? wy : uniform(w.min_opening(), w.max_opening());
    const float hi = w.has_max_opening_center() ? w.max_opening_center() : arena;
    // The opening's centre, moved so that the opening lies inside the arena.
    auto centre = [&](float width) {
      const float c = uniform(w.min_opening_center(), hi);
      return width >= arena ? arena / 2 : std::clamp(c, width / 2, arena - width / 2);
    };
    const float cy = centre(wy), cz = centre(wz);
    const float y0 = std::max(0.0f, cy - wy / 2), y1 = std::min(arena, cy + wy / 2);
    const float z0 = std::max(0.0f, cz - wz / 2), z1 = std::min(arena, cz + wz / 2);
    const std::vector<BoxSpec> wall = WallWithOpening(x, w.thickness(), arena, y0, y1, z0, z1);
    boxes.insert(boxes.end(), wall.begin(), wall.end());
  }
  return boxes;
}

std::vector<Scenario> MixtureMembers(const Scenario& trained) {
  Scenario base = trained;
  base.clear_mixture();
  if (trained.mixture_size() == 0) return {base};
  std::vector<Scenario> members;
  for (const Scenario& m : trained.mixture()) {
    Scenario member = base;
    member.MergeFrom(m);
    members.push_back(std::move(member));
  }
  return members;
}

std::vector<int> MixtureStage(const std::vector<Scenario>& members, float progress) {
  std::vector<int> drawn;
  for (int i = 0; i < static_cast<int>(members.size()); ++i)
    if (members[i].from_progress() <= progress && progress < members[i].until_progress())
      drawn.push_back(i);
  // The end of the run (progress 1) is the last stage's.
  if (drawn.empty() && progress >= 1)
    for (int i = 0; i < static_cast<int>(members.size()); ++i)
      if (members[i].until_progress() >= 1) drawn.push_back(i);
  return drawn;
}

Scenario TrainingScenario(const Scenario& s) {
  Scenario t = s;
  t.clear_training();
  t.MergeFrom(s.training());
  t.clear_training();
  return t;
}

}  // namespace swarm
