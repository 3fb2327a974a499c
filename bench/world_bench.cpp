// world_bench: the world's performance budgets (DESIGN.md "Performance budgets",
// docs/benchmarks.md), each as a ratio against a reference measured in the same run.
//
//   FULL       agent-steps/s of World::Step (physics, sensors, observations, rewards, ...)
//              on table1_arena100, driven by the scripted controller (timed separately).
//   RAW        the same Bullet scene stepped by Bullet alone: 23 spheres, the episode's
//              obstacles, stepSimulation(dt, 1, dt), central forces, 23 x 18 ToF rays
//              with btCollisionWorld::rayTest. Budget: FULL step time <= 0.6 x RAW step
//              time. The world's own ToF method (world/tof.h) is also timed on the RAW
//              scene, apart from RAW, and its readings compared with rayTest's.
//   GEODESIC   share of Step time spent on geodesic distances on exp6c_complex (16 moving
//              targets, 200 obstacles). Budget: <= 20%. exp3_wall is reported as information.
//
// Single-threaded. Every figure is a wall-clock (steady_clock) sum over the timed calls only.
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "bench/machine.h"
#include "world/flight_controller.h"
#include "world/scenario.h"
#include "world/scripted.h"
#include "world/tof.h"
#include "world/world.h"

#ifndef SWARM_SOURCE_DIR
#define SWARM_SOURCE_DIR "."
#endif

namespace {

using swarm::Vec3f;
using swarm::bench::Clock;
using swarm::bench::CpuInfo;
using swarm::bench::LoadAverage;
using swarm::bench::Seconds;

constexpr double kFullBudget = 0.6;       // full step <= 0.6 x raw
constexpr double kGeodesicBudget = 0.20;  // geodesic <= 20% of step time

struct Options {
  std::string scenarios = SWARM_SOURCE_DIR "/scenarios";
  int episodes = 5;      // FULL / RAW episodes
  int geo_episodes = 3;  // GEODESIC episodes per scenario
  int steps = 0;         // steps per episode; 0: the scenario's episode_steps
  int warmup = 300;      // untimed steps before the timed episodes
  bool strict = false;   // exit 1 when a budget is over
  std::string only;      // "full" or "geodesic": run that section alone
};

[[noreturn]] void Usage(const char* error) {
  if (error != nullptr) std::fprintf(stderr, "world_bench: %s\n\n", error);
  std::fprintf(
      error ? stderr : stdout,
      "usage: world_bench [--scenarios DIR] [--episodes N] [--geo-episodes N]\n"
      "                   [--steps N] [--warmup N] [--quick] [--strict] [--only full|geodesic]\n"
      "  --scenarios DIR    scenario files (default %s/scenarios)\n"
      "  --episodes N       FULL/RAW episodes (default 5)\n"
      "  --geo-episodes N   GEODESIC episodes per scenario (default 3)\n"
      "  --steps N          steps per episode (default: the scenario's, 900)\n"
      "  --warmup N         untimed warm-up steps (default 300)\n"
      "  --quick            1 episode of 200 steps each (a smoke test, not a measurement)\n"
      "  --strict           exit 1 when a budget is OVER\n"
      "  --only SECTION     full (FULL vs RAW) or geodesic alone, e.g. for perf record\n",
      SWARM_SOURCE_DIR);
  std::exit(error ? 2 : 0);
}

Options Parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) Usage((arg + " needs a value").c_str());
      return argv[++i];
    };
    auto number = [&]() {
      const std::string v = value();
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || n < 0) Usage((arg + ": not a non-negative integer").c_str());
      return static_cast<int>(n);
    };
    if (arg == "--help" || arg == "-h")
      Usage(nullptr);
    else if (arg == "--scenarios")
      o.scenarios = value();
    else if (arg == "--episodes")
      o.episodes = std::max(1, number());
    else if (arg == "--geo-episodes")
      o.geo_episodes = std::max(1, number());
    else if (arg == "--steps")
      o.steps = number();
    else if (arg == "--warmup")
      o.warmup = number();
    else if (arg == "--quick")
      o.episodes = o.geo_episodes = 1, o.steps = 200, o.warmup = 50;
    else if (arg == "--strict")
      o.strict = true;
    else if (arg == "--only") {
      o.only = value();
      if (o.only != "full" && o.only != "geodesic") Usage("--only takes full or geodesic");
    } else
      Usage(("unknown option " + arg).c_str());
  }
  return o;
}

void PrintHeader(const Options& o) {
  std::printf("world_bench  (docs/benchmarks.md)\n");
  std::printf("cpu:       %s (family %s, model %s, stepping %s), %u logical cpus\n",
              CpuInfo("model name").c_str(), CpuInfo("cpu family").c_str(),
              CpuInfo("model\t").c_str(), CpuInfo("stepping").c_str(),
              std::thread::hardware_concurrency());
  std::printf("compiler:  %s, build type %s\n", SWARM_BENCH_COMPILER, SWARM_BENCH_BUILD_TYPE);
  std::printf("flags:     %s\n", SWARM_BENCH_FLAGS);
  const bool native = std::string(SWARM_BENCH_FLAGS).find("-march=native") != std::string::npos;
  std::printf("-march=native: %s", native ? "yes" : "no");
#if defined(__AVX512F__)
  std::printf(" (AVX-512 code enabled)");
#elif defined(__AVX2__)
  std::printf(" (AVX2 code enabled)");
#endif
  std::printf("; Bullet is the system library (its own flags), btScalar %s\n",
              sizeof(btScalar) == sizeof(double) ? "double" : "float");
  std::printf("threads:   1 (everything below runs on the calling thread)\n");
  std::printf("loadavg:   %s at start\n", LoadAverage().c_str());
  std::printf("scenarios: %s\n", o.scenarios.c_str());
}

swarm::Scenario Load(const Options& o, const char* file) {
  const std::string path = o.scenarios + "/" + file;
  try {
    return swarm::LoadScenario(path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "world_bench: %s\n", e.what());
    std::exit(1);
  }
}

// ---------------------------------------------------------------------------------------
// RAW: Bullet alone. Same configuration, bodies and filter groups as world.cpp builds, and
// nothing beyond what Bullet needs to move the spheres and cast the ToF rays.

constexpr int kAgentGroup = 1 << 6;
constexpr int kObstacleGroup = 1 << 7;

class RawScene {
 public:
  RawScene(const swarm::Scenario& s, const std::vector<swarm::World::ObstacleView>& obstacles,
           std::span<const Vec3f> start, std::span<const Vec3f> dirs)
      : sphere_(s.agents().radius()), dirs_(dirs.begin(), dirs.end()) {
    const swarm::Agents& ag = s.agents();
    n_ = static_cast<int>(start.size());
    mass_ = ag.mass();
    controller_ = swarm::FlightController(ag, s.physics().time_step());
    drag_ = s.physics().linear_drag();
    g_ = s.physics().gravity();
    dt_ = s.physics().time_step();
    range_ = s.sensing().sensor_range();
    world_.setGravity({0, 0, -g_});
    btVector3 inertia(0, 0, 0);
    sphere_.calculateLocalInertia(mass_, inertia);
    for (int i = 0; i < n_; ++i) {
      btTransform tr;
      tr.setIdentity();
      tr.setOrigin({start[i].x, start[i].y, start[i].z});
      states_.push_back(std::make_unique<btDefaultMotionState>(tr));
      btRigidBody::btRigidBodyConstructionInfo info(mass_, states_.back().get(), &sphere_, inertia);
      auto body = std::make_unique<btRigidBody>(info);
      body->setAngularFactor(0);
      body->setActivationState(DISABLE_DEACTIVATION);
      world_.addRigidBody(body.get(), kAgentGroup, kAgentGroup | kObstacleGroup);
      agents_.push_back(std::move(body));
    }
    // Moving obstacles (none in table1_arena100) are placed where they are now and stay.
    for (const auto& o : obstacles) {
      const swarm::ShapeGeom& g = o.geom;
      std::unique_ptr<btCollisionShape> shape;
      if (g.shape == swarm::SPHERE)
        shape = std::make_unique<btSphereShape>(g.half.x);
      else if (g.shape == swarm::CYLINDER)
        shape = std::make_unique<btCylinderShapeZ>(btVector3(g.half.x, g.half.y, g.half.z));
      else
        shape = std::make_unique<btBoxShape>(btVector3(g.half.x, g.half.y, g.half.z));
      btTransform tr;
      tr.setIdentity();
      tr.setOrigin({g.center.x, g.center.y, g.center.z});
      states_.push_back(std::make_unique<btDefaultMotionState>(tr));
      btRigidBody::btRigidBodyConstructionInfo info(0, states_.back().get(), shape.get());
      auto body = std::make_unique<btRigidBody>(info);
      body->setUserIndex2(static_cast<int>(geoms_.size()));  // for ExactTof only
      world_.addRigidBody(body.get(), kObstacleGroup, kAgentGroup);
      geoms_.push_back(g);
      shapes_.push_back(std::move(shape));
      obstacles_.push_back(std::move(body));
    }
    vel_.assign(n_, btVector3(0, 0, 0));
    integral_.assign(n_, Vec3f{});
    tof_.assign(static_cast<size_t>(n_) * dirs_.size(), 0);
  }

  ~RawScene() {
    for (auto& b : obstacles_) world_.removeRigidBody(b.get());
    for (auto& b : agents_) world_.removeRigidBody(b.get());
  }
  RawScene(const RawScene&) = delete;
  RawScene& operator=(const RawScene&) = delete;

  // One step with the same action -> force law as World::Step (world/flight_controller.h),
  // then the ToF rays.
  void Step(const float* actions) {
    const auto t0 = Clock::now();
    for (int a = 0; a < n_; ++a) {
      const Vec3f v{vel_[a].x(), vel_[a].y(), vel_[a].z()};
      const Vec3f acc = controller_.Thrust({actions[3 * a], actions[3 * a + 1], actions[3 * a + 2]},
                                           v, &integral_[a]) +
                        swarm::DragAcceleration(drag_, v, {});
      agents_[a]->applyCentralForce(btVector3(acc.x, acc.y, acc.z) * mass_);
    }
    world_.stepSimulation(dt_, 1, dt_);
    const auto t1 = Clock::now();
    const int j_count = static_cast<int>(dirs_.size());
    for (int a = 0; a < n_; ++a) {
      const btRigidBody* body = agents_[a].get();
      vel_[a] = body->getLinearVelocity();
      const btVector3 from = body->getWorldTransform().getOrigin();
      for (int j = 0; j < j_count; ++j) {
        const btVector3 to = from + btVector3(dirs_[j].x, dirs_[j].y, dirs_[j].z) * range_;
        btCollisionWorld::ClosestRayResultCallback hit(from, to);
        hit.m_collisionFilterGroup = kAgentGroup;    // skips the spheres: they are not in
        hit.m_collisionFilterMask = kObstacleGroup;  // the obstacle group
        world_.rayTest(from, to, hit);
        tof_[static_cast<size_t>(a) * j_count + j] =
            hit.hasHit() ? 1.0f - static_cast<float>(hit.m_closestHitFraction) : 0.0f;
      }
    }
    const auto t2 = Clock::now();
    physics_s_ += Seconds(t0, t1);
    rays_s_ += Seconds(t1, t2);
  }

  // Not part of RAW: the world's ToF method (one broadphase query per agent, exact ray-shape
  // tests) on this scene as it is now, readings into `out`.
  void ExactTof(swarm::TofSensors& tof, std::span<float> out) {
    const size_t j_count = dirs_.size();
    for (int a = 0; a < n_; ++a)
      tof.Read(broadphase_, kObstacleGroup, geoms_, position(a), out.subspan(a * j_count, j_count));
  }

  // Time in the force + stepSimulation part and in the ray part of Step().
  double physics_seconds() const { return physics_s_; }
  double ray_seconds() const { return rays_s_; }

  std::span<const float> tof() const { return tof_; }
  Vec3f position(int a) const {
    const btVector3& p = agents_[a]->getWorldTransform().getOrigin();
    return {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
  }
  int contacts() { return world_.getDispatcher()->getNumManifolds(); }

 private:
  btDefaultCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_{&config_};
  btDbvtBroadphase broadphase_;
  btSequentialImpulseConstraintSolver solver_;
  btDiscreteDynamicsWorld world_{&dispatcher_, &broadphase_, &solver_, &config_};
  btSphereShape sphere_;
  std::vector<Vec3f> dirs_;
  std::vector<swarm::ShapeGeom> geoms_;
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<btDefaultMotionState>> states_;
  std::vector<std::unique_ptr<btRigidBody>> agents_, obstacles_;
  std::vector<btVector3> vel_;
  std::vector<Vec3f> integral_;  // the flight controller's, per agent
  std::vector<float> tof_;
  double physics_s_ = 0, rays_s_ = 0;
  int n_ = 0;
  swarm::FlightController controller_;
  float mass_ = 1, drag_ = 0, g_ = 0, dt_ = 0.02f, range_ = 7;
};

int64_t Hits(std::span<const float> tof) {
  int64_t h = 0;
  for (float t : tof) h += t > 0;
  return h;
}

// ---------------------------------------------------------------------------------------
// FULL vs RAW on table1_arena100. Per episode, the RAW scene is built from the episode's
// obstacles and start positions and replays the scripted actions FULL recorded (open loop,
// so the swarms drift apart where FULL respawned an agent). Reset and scene construction
// are not timed.

struct Pair {
  double full_s = 0, ctrl_s = 0, reset_s = 0, raw_s = 0, full_geo_s = 0, raw_phys_s = 0,
         raw_ray_s = 0, exact_s = 0;
  int64_t steps = 0, full_hits = 0, raw_hits = 0, rays = 0, respawns = 0;
  // ExactTof on the RAW scene: readings more than 1e-3 from rayTest's, and how: rayTest's
  // hit nearer or farther, or only one of the two hits.
  int64_t raw_nearer = 0, raw_farther = 0, raw_only = 0, exact_only = 0;
  double drift = 0;  // mean |p_raw - p_full| at the episode's end (per episode, not summed)

  // Sums another episode's times and counts into this one.
  Pair& operator+=(const Pair& p) {
    for (auto [mine, theirs] : {std::pair{&full_s, p.full_s},
                                {&ctrl_s, p.ctrl_s},
                                {&reset_s, p.reset_s},
                                {&raw_s, p.raw_s},
                                {&full_geo_s, p.full_geo_s},
                                {&raw_phys_s, p.raw_phys_s},
                                {&raw_ray_s, p.raw_ray_s},
                                {&exact_s, p.exact_s}})
      *mine += theirs;
    for (auto [mine, theirs] : {std::pair{&steps, p.steps},
                                {&full_hits, p.full_hits},
                                {&raw_hits, p.raw_hits},
                                {&rays, p.rays},
                                {&respawns, p.respawns},
                                {&raw_nearer, p.raw_nearer},
                                {&raw_farther, p.raw_farther},
                                {&raw_only, p.raw_only},
                                {&exact_only, p.exact_only}})
      *mine += theirs;
    return *this;
  }
};

// The summary lines of FULL vs RAW over all timed episodes (`ratios`: per episode, sorted);
// returns whether the ratio is within the budget.
bool PrintFullVsRaw(const Pair& total, int n, int j_count, int episodes,
                    const std::vector<double>& ratios) {
  const double as = static_cast<double>(total.steps) * n;
  const double ratio = total.full_s / total.raw_s;
  std::printf("   FULL  World::Step        %9.0f agent-steps/s  (%.1f us/step, %lld steps)\n",
              as / total.full_s, 1e6 * total.full_s / total.steps,
              static_cast<long long>(total.steps));
  std::printf("   RAW   Bullet reference   %9.0f agent-steps/s  (%.1f us/step)\n", as / total.raw_s,
              1e6 * total.raw_s / total.steps);
  std::printf("         of which forces + stepSimulation %.1f us/step, %d ray tests %.1f us/step\n",
              1e6 * total.raw_phys_s / total.steps, n * j_count,
              1e6 * total.raw_ray_s / total.steps);
  std::printf(
      "   exact ToF (world/tof.h, what FULL runs) on the RAW scene, not in RAW: %.1f us/step "
      "for the same rays (%.1fx faster than rayTest)\n",
      1e6 * total.exact_s / total.steps, total.raw_ray_s / total.exact_s);
  std::printf(
      "         readings more than 1e-3 from rayTest's: %lld of %lld (rayTest's hit nearer %lld, "
      "farther %lld; only rayTest hits %lld, only exact %lld)\n",
      static_cast<long long>(total.raw_nearer + total.raw_farther + total.raw_only +
                             total.exact_only),
      static_cast<long long>(total.rays), static_cast<long long>(total.raw_nearer),
      static_cast<long long>(total.raw_farther), static_cast<long long>(total.raw_only),
      static_cast<long long>(total.exact_only));
  std::printf(
      "   FULL's geodesic_seconds: %.1f us/step (%.1f%% of FULL; table1 uses geodesic "
      "distance)\n",
      1e6 * total.full_geo_s / total.steps, 100 * total.full_geo_s / total.full_s);
  std::printf("   ctrl  ScriptedActions    %9.0f agent-steps/s  (%.1f us/step, not in FULL)\n",
              as / total.ctrl_s, 1e6 * total.ctrl_s / total.steps);
  std::printf("   reset World::Reset       %.2f ms each (not in FULL)\n",
              1e3 * total.reset_s / episodes);
  std::printf("   ray hit fraction: full %.3f, raw %.3f (the scenes' ray work should be alike)\n",
              double(total.full_hits) / total.rays, double(total.raw_hits) / total.rays);
  std::printf(
      "   ratio full_time/raw_time = %.2f  (per episode: min %.2f, median %.2f, max %.2f)\n", ratio,
      ratios.front(), ratios[ratios.size() / 2], ratios.back());
  const bool pass = ratio <= kFullBudget;
  std::printf("   budget: full step <= %.1fx raw: %.2fx %s\n", kFullBudget, ratio,
              pass ? "PASS" : "OVER");
  return pass;
}

// FULL and RAW side by side on one scenario: the world, the actions FULL took (RAW replays
// them) and the exact ToF that RAW's scene is also read with.
struct FullVsRaw {
  FullVsRaw(const swarm::Scenario& s, int steps)
      : scenario(s),
        world(s, s.seed()),
        n(world.num_agents()),
        j_count(static_cast<int>(world.tof_directions().size())),
        actions(3 * n),
        obs(static_cast<size_t>(n) * world.obs_size()),
        rewards(n),
        recorded(static_cast<size_t>(steps) * 3 * n),
        exact_tof(world.tof_directions(), s.sensing().sensor_range()),
        exact(static_cast<size_t>(n) * j_count) {}

  // FULL's steps [b, e): the scripted actions, recorded, and World::Step, timed apart.
  void FullSteps(int b, int e, Pair& p) {
    for (int s = b; s < e; ++s) {
      const auto c0 = Clock::now();
      swarm::ScriptedActions(world, actions);
      const double g0 = world.geodesic_seconds();
      const auto c1 = Clock::now();
      world.Step(actions, obs, rewards);
      const auto c2 = Clock::now();
      p.ctrl_s += Seconds(c0, c1);
      p.full_s += Seconds(c1, c2);
      p.full_geo_s += world.geodesic_seconds() - g0;
      p.full_hits += Hits(world.tof());
      p.respawns += world.events().obstacle_collisions + world.events().exits;
      std::copy(actions.begin(), actions.end(), recorded.begin() + static_cast<size_t>(s) * 3 * n);
    }
  }

  // RAW replaying steps [b, e), then its scene read with the exact ToF (timed apart).
  void RawSteps(RawScene& raw, int b, int e, Pair& p) {
    for (int s = b; s < e; ++s) {
      const auto r0 = Clock::now();
      raw.Step(&recorded[static_cast<size_t>(s) * 3 * n]);
      const auto r1 = Clock::now();
      p.raw_s += Seconds(r0, r1);
      p.raw_hits += Hits(raw.tof());
      raw.ExactTof(exact_tof, exact);
      p.exact_s += Seconds(r1, Clock::now());
      for (size_t k = 0; k < exact.size(); ++k) {
        const float x = exact[k], r = raw.tof()[k];
        if (std::fabs(x - r) <= 1e-3f) continue;
        ++(x == 0 ? p.raw_only : r == 0 ? p.exact_only : r > x ? p.raw_nearer : p.raw_farther);
      }
    }
  }

  // One episode of each, in alternating blocks of kBlock steps (FULL, then RAW replaying
  // the block's actions) so that both see the same machine state; then the reset, timed.
  void Episode(int count, Pair& p) {
    constexpr int kBlock = 150;
    RawScene raw(scenario, world.obstacles(), world.agent_positions(), world.tof_directions());
    for (int b = 0; b < count; b += kBlock) {
      const int e = std::min(count, b + kBlock);
      FullSteps(b, e, p);
      RawSteps(raw, b, e, p);
    }
    p.raw_phys_s += raw.physics_seconds();
    p.raw_ray_s += raw.ray_seconds();
    for (int a = 0; a < n; ++a)
      p.drift += Distance(raw.position(a), world.agent_positions()[a]) / n;
    p.steps += count;
    p.rays += static_cast<int64_t>(count) * n * j_count;
    const auto r0 = Clock::now();
    world.Reset();
    p.reset_s += Seconds(r0, Clock::now());
  }

  const swarm::Scenario& scenario;
  swarm::World world;
  const int n, j_count;
  std::vector<float> actions, obs, rewards, recorded;
  swarm::TofSensors exact_tof;
  std::vector<float> exact;
};

bool RunFullVsRaw(const Options& o) {
  const swarm::Scenario scenario = Load(o, "table1_arena100.pbtxt");
  const int steps =
      o.steps > 0 ? std::min(o.steps, scenario.episode_steps()) : scenario.episode_steps();
  FullVsRaw run(scenario, steps);
  const int n = run.n;
  std::printf(
      "\n== FULL vs RAW: %s (arena %.0f, %d agents, %d obstacles, J=%d rays of %.0f, "
      "dt %.3f), seed %llu\n",
      scenario.name().c_str(), scenario.arena_size(), n,
      static_cast<int>(run.world.obstacles().size()), run.j_count,
      scenario.sensing().sensor_range(), scenario.physics().time_step(),
      static_cast<unsigned long long>(scenario.seed()));
  std::printf("   %d timed episodes x %d steps after %d warm-up steps of each\n", o.episodes, steps,
              o.warmup);
  if (o.warmup > 0) {
    Pair warm;
    run.Episode(std::min(o.warmup, steps), warm);
  }
  Pair total;
  std::vector<double> ratios;
  for (int e = 0; e < o.episodes; ++e) {
    Pair p;
    run.Episode(steps, p);
    const double as = static_cast<double>(p.steps) * n;
    std::printf(
        "   episode %d: full %7.1f us/step (%8.0f agent-steps/s)  raw %6.1f us/step "
        "(%8.0f agent-steps/s)  ratio %.2f  ray hits full %.3f raw %.3f  respawns %lld  "
        "end drift %.1f\n",
        e + 1, 1e6 * p.full_s / p.steps, as / p.full_s, 1e6 * p.raw_s / p.steps, as / p.raw_s,
        p.full_s / p.raw_s, double(p.full_hits) / p.rays, double(p.raw_hits) / p.rays,
        static_cast<long long>(p.respawns), p.drift);
    ratios.push_back(p.full_s / p.raw_s);
    total += p;
  }
  std::sort(ratios.begin(), ratios.end());
  return PrintFullVsRaw(total, n, run.j_count, o.episodes, ratios);
}

// ---------------------------------------------------------------------------------------
// GEODESIC share: world.geodesic_seconds() gained inside Step calls / Step time.

bool RunGeodesic(const Options& o, const char* file, bool budgeted) {
  const swarm::Scenario scenario = Load(o, file);
  swarm::World world(scenario, scenario.seed());
  const int n = world.num_agents();
  const int steps =
      o.steps > 0 ? std::min(o.steps, scenario.episode_steps()) : scenario.episode_steps();
  std::vector<float> actions(3 * n), obs(static_cast<size_t>(n) * world.obs_size()), rewards(n);
  std::printf(
      "\n== GEODESIC: %s (arena %.0f, %d agents, %d targets, %d obstacles, %d^3 voxels "
      "of %.2f, %s), seed %llu%s\n",
      scenario.name().c_str(), scenario.arena_size(), n, world.num_targets(),
      static_cast<int>(world.obstacles().size()), world.grid().n(), world.grid().voxel(),
      scenario.distance() == swarm::GEODESIC ? "geodesic" : "euclidean",
      static_cast<unsigned long long>(scenario.seed()), budgeted ? "" : "  [information]");
  std::printf("   %d timed episodes x %d steps after %d warm-up steps\n", o.geo_episodes, steps,
              o.warmup);
  for (int s = 0; s < std::min(o.warmup, steps); ++s) {
    swarm::ScriptedActions(world, actions);
    world.Step(actions, obs, rewards);
  }
  world.Reset();
  double step_s = 0, ctrl_s = 0, geo_s = 0;
  int64_t updates = 0, total = 0;
  for (int e = 0; e < o.geo_episodes; ++e) {
    if (e > 0) world.Reset();
    double ep_step = 0, ep_geo = 0;
    int64_t ep_updates = 0;
    for (int s = 0; s < steps; ++s) {
      const auto c0 = Clock::now();
      swarm::ScriptedActions(world, actions);
      const double g0 = world.geodesic_seconds();
      const int64_t u0 = world.geodesic_updates();
      const auto c1 = Clock::now();
      world.Step(actions, obs, rewards);
      const auto c2 = Clock::now();
      ctrl_s += Seconds(c0, c1);
      ep_step += Seconds(c1, c2);
      ep_geo += world.geodesic_seconds() - g0;
      ep_updates += world.geodesic_updates() - u0;
    }
    std::printf("   episode %d: step %7.1f us  geodesic %7.1f us (%5.1f%%)  %lld field updates\n",
                e + 1, 1e6 * ep_step / steps, 1e6 * ep_geo / steps, 100 * ep_geo / ep_step,
                static_cast<long long>(ep_updates));
    step_s += ep_step, geo_s += ep_geo, updates += ep_updates, total += steps;
  }
  const double share = geo_s / step_s;
  std::printf("   World::Step %9.0f agent-steps/s  (%.1f us/step); ScriptedActions %.1f us/step\n",
              double(total) * n / step_s, 1e6 * step_s / total, 1e6 * ctrl_s / total);
  std::printf(
      "   geodesic_seconds %.3f s of %.3f s Step time = %.1f%%; geodesic_updates %lld "
      "(%.2f per step)\n",
      geo_s, step_s, 100 * share, static_cast<long long>(updates), double(updates) / total);
  const bool pass = share <= kGeodesicBudget;
  std::printf("   %sgeodesic updates <= %.0f%% of step time: %.1f%% %s\n",
              budgeted ? "budget: " : "(information, no budget) ", 100 * kGeodesicBudget,
              100 * share, pass ? "PASS" : "OVER");
  return pass || !budgeted;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = Parse(argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  PrintHeader(o);
  const bool full_ok = o.only == "geodesic" || RunFullVsRaw(o);
  const bool geo_ok = o.only == "full" || RunGeodesic(o, "exp6c_complex.pbtxt", true);
  if (o.only != "full") RunGeodesic(o, "exp3_wall.pbtxt", false);
  std::printf("\nloadavg:   %s at end\n", LoadAverage().c_str());
  std::printf("summary:   full step <= %.1fx raw %s; geodesic updates <= 20%% of step time %s\n",
              kFullBudget,
              o.only == "geodesic" ? "(not run)"
              : full_ok            ? "PASS"
                                   : "OVER",
              o.only == "full" ? "(not run)"
              : geo_ok         ? "PASS"
                               : "OVER");
  return o.strict && !(full_ok && geo_ok) ? 1 : 0;
}
