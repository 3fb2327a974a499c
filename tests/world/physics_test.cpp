// Tests for the forces of world/world.h: gravity and drag act on a drone whose PI velocity
// controller knows neither, under one thrust limit; wind acts through the drag; angular drag
// is inert. Expected values are the steady states of the continuous closed loop
// (docs/paper-mapping.md, "Forces"): with Kp = 1 / tau and Ki = 1 / (tau T_i),
//   x'' + (Kp + drag) x' + Ki x = disturbance.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "tests/world/refusal.h"
#include "world/scenario.h"
#include "world/world.h"

namespace swarm {
namespace {

// One drone in the middle of an empty 100-unit arena, target far away (it plays no part).
Scenario OneDrone() {
  Scenario s;
  s.set_name("physics");
  s.set_arena_size(100);
  s.mutable_agents()->set_count(1);
  s.mutable_sensing()->set_tof_sensors(0);
  s.mutable_targets()->set_count(1);
  auto* p = s.mutable_targets()->add_placed()->mutable_position();
  p->set_x(90), p->set_y(90), p->set_z(90);
  s.set_distance(EUCLIDEAN);
  s.set_episode_steps(100000);
  return s;
}

// Holds action `u` for `seconds`; returns the drone's position and velocity.
struct Motion3 {
  Vec3f pos, vel;
};
Motion3 Hold(World* w, Vec3f u, float seconds, Vec3f start = {50, 50, 50}) {
  if (w->step() == 0) w->SetAgentPosition(0, start);
  std::vector<float> actions = {u.x, u.y, u.z}, obs(w->obs_size()), rewards(1);
  const int steps = static_cast<int>(std::lround(seconds / w->scenario().physics().time_step()));
  for (int i = 0; i < steps; ++i) w->Step(actions, obs, rewards);
  return {w->agent_positions()[0], w->agent_velocities()[0]};
}

// Gravity is not compensated by the controller: a hovering drone sinks until the integral
// carries its weight, x_ss = -g / Ki = -g tau T_i = -0.981, and then holds.
TEST(Physics, GravitySinksAHoveringDroneUntilTheIntegralCarriesIt) {
  Scenario s = OneDrone();
  s.mutable_physics()->set_gravity(9.81f);
  ValidateScenario(s, nullptr);
  World w(s, 1);
  const Motion3 after = Hold(&w, {0, 0, 0}, 15);
  EXPECT_NEAR(after.pos.z - 50, -0.981f, 0.05f);
  EXPECT_NEAR(after.vel.z, 0, 1e-3f);
  EXPECT_NEAR(after.pos.x, 50, 1e-4f);

  Scenario off = OneDrone();
  ValidateScenario(off, nullptr);
  World still(off, 1);
  EXPECT_EQ(Hold(&still, {0, 0, 0}, 15).pos.z, 50.0f);  // without gravity nothing moves
}

// With the proportional controller alone (integral_time 0) the drone sinks for ever, at
// v = -g tau.
TEST(Physics, ProportionalControllerSinksAtGTau) {
  Scenario s = OneDrone();
  s.mutable_physics()->set_gravity(9.81f);
  s.mutable_agents()->set_integral_time(0);
  ValidateScenario(s, nullptr);
  World w(s, 1);
  EXPECT_NEAR(Hold(&w, {0, 0, 0}, 2).vel.z, -0.981f, 0.01f);
}

// Unity's drag slows a drone: v_ss = v_cmd / (1 + drag tau) with the proportional controller;
// the integral recovers the commanded speed while the thrust suffices.
TEST(Physics, LinearDragSlowsTheProportionalControllerAndTheIntegralMakesUpForIt) {
  for (const float drag : {0.25f, 0.5f, 1.0f}) {
    Scenario s = OneDrone();
    s.mutable_physics()->set_linear_drag(drag);
    s.mutable_agents()->set_integral_time(0);
    ValidateScenario(s, nullptr);
    World p(s, 1);
    EXPECT_NEAR(Hold(&p, {1, 0, 0}, 2, {5, 50, 50}).vel.x, 6 / (1 + 0.1f * drag), 0.01f) << drag;
    s.mutable_agents()->clear_integral_time();
    World pi(s, 1);
    EXPECT_NEAR(Hold(&pi, {1, 0, 0}, 8, {5, 50, 50}).vel.x, 6, 0.01f) << drag;
  }
}

// One thrust limit: with gravity above max_acceleration a drone cannot even hover, and full
// climb leaves it falling at g - a_max.
TEST(Physics, HoveringUsesTheSameThrustLimit) {
  Scenario s = OneDrone();
  s.mutable_physics()->set_gravity(13);
  ValidateScenario(s, nullptr);
  World w(s, 1);
  const Motion3 after = Hold(&w, {0, 0, 1}, 1);
  EXPECT_NEAR(after.vel.z, -(13 - 12) * 1.0f, 0.05f);
}

// Saturation keeps the commanded direction, the weight's support included: from hover under
// gravity 9.81 a full sideways command (acceleration 60 asked, 6 units/s over tau 0.1 s)
// gets nearly all of the thrust sideways, 12 * 60 / |(60, 0, 9.81)| = 11.84, and the drone
// sinks while the command lasts.
TEST(Physics, SaturationTipsTheThrustAndCostsHeight) {
  Scenario s = OneDrone();
  s.mutable_physics()->set_gravity(9.81f);
  ValidateScenario(s, nullptr);
  World w(s, 1);
  const Motion3 hover = Hold(&w, {0, 0, 0}, 15, {5, 50, 50});
  std::vector<float> actions = {1, 0, 0}, obs(w.obs_size()), rewards(1);
  w.Step(actions, obs, rewards);
  const float ax = w.agent_velocities()[0].x / 0.02f;
  EXPECT_NEAR(ax, 12 * 60 / std::sqrt(60 * 60 + 9.81f * 9.81f), 0.2f);
  const Motion3 go = Hold(&w, {1, 0, 0}, 0.5f);
  EXPECT_LT(go.pos.z, hover.pos.z - 0.3f);
}

// Wind pushes through the drag: with the proportional controller the drone drifts downwind
// at v = drag w / (Kp + drag); with the integral it settles x_ss = drag w / Ki downwind.
TEST(Physics, WindDriftsADroneThroughTheDrag) {
  Scenario s = OneDrone();
  s.mutable_physics()->set_linear_drag(0.5f);
  s.mutable_physics()->mutable_wind()->mutable_mean()->set_x(3);
  s.mutable_agents()->set_integral_time(0);
  ValidateScenario(s, nullptr);
  World p(s, 1);
  EXPECT_NEAR(Hold(&p, {0, 0, 0}, 3).vel.x, 0.5f * 3 / (10 + 0.5f), 1e-3f);
  s.mutable_agents()->clear_integral_time();
  World pi(s, 1);
  const Motion3 settled = Hold(&pi, {0, 0, 0}, 20);
  EXPECT_NEAR(settled.pos.x - 50, 0.5f * 3 / 10, 0.01f);
  EXPECT_NEAR(settled.vel.x, 0, 1e-3f);
}

using testing::Refusal;

// Wind without drag would do nothing; a NaN or infinite wind would make NaN positions.
TEST(Physics, WindWithoutDragOrNotFiniteIsRefused) {
  Scenario s = OneDrone();
  s.mutable_physics()->mutable_wind()->set_gust_std(1);
  EXPECT_NE(Refusal(s).find("physics.wind: acts through the drag"), std::string::npos)
      << Refusal(s);
  s.mutable_physics()->set_linear_drag(0.25f);
  s.mutable_physics()->mutable_wind()->mutable_mean()->set_x(std::nanf(""));
  EXPECT_NE(Refusal(s).find("physics.wind.mean.x"), std::string::npos) << Refusal(s);
  s.mutable_physics()->mutable_wind()->clear_mean();
  s.mutable_physics()->mutable_wind()->set_gust_std(std::numeric_limits<float>::infinity());
  EXPECT_NE(Refusal(s).find("physics.wind.gust_std"), std::string::npos) << Refusal(s);
}

// Gusts: an Ornstein-Uhlenbeck process per axis with the stationary deviation asked for, the
// correlation exp(-dt / gust_time) from step to step, drawn from the seed.
TEST(Physics, GustsHaveTheirDeviationAndCorrelationAndFollowTheSeed) {
  Scenario s = OneDrone();
  s.mutable_physics()->set_linear_drag(0.5f);
  s.mutable_physics()->mutable_wind()->set_gust_std(2);
  s.mutable_physics()->mutable_wind()->set_gust_time(0.2f);
  ValidateScenario(s, nullptr);
  World a(s, 3), b(s, 3), c(s, 4);
  std::vector<float> actions = {0, 0, 0}, obs(a.obs_size()), rewards(1);
  double sum2 = 0, lag = 0;
  float prev = 0;
  const int steps = 40000;
  bool differs = false;
  for (int i = 0; i < steps; ++i) {
    a.Step(actions, obs, rewards);
    b.Step(actions, obs, rewards);
    c.Step(actions, obs, rewards);
    ASSERT_EQ(a.state().gust, b.state().gust);
    differs |= !(a.state().gust == c.state().gust);
    const float g = a.state().gust.y;
    sum2 += g * g;
    lag += g * prev;
    prev = g;
  }
  EXPECT_TRUE(differs);
  EXPECT_NEAR(std::sqrt(sum2 / steps), 2.0, 0.15);
  EXPECT_NEAR(lag / sum2, std::exp(-0.02 / 0.2), 0.02);
}

// Angular drag is inert: rotation is locked.
TEST(Physics, AngularDragChangesNothing) {
  Scenario s = OneDrone();
  s.mutable_agents()->set_count(5);
  s.mutable_physics()->set_gravity(9.81f);
  s.mutable_physics()->set_linear_drag(0.25f);
  ValidateScenario(s, nullptr);
  Scenario t = s;
  t.mutable_physics()->set_angular_drag(0.9f);
  World a(s, 2), b(t, 2);
  std::vector<float> actions = {1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, -1, 1};
  std::vector<float> obs(5 * a.obs_size()), rewards(5);
  for (int i = 0; i < 300; ++i) {
    a.Step(actions, obs, rewards);
    b.Step(actions, obs, rewards);
  }
  EXPECT_EQ(std::memcmp(a.agent_positions().data(), b.agent_positions().data(),
                        a.agent_positions().size_bytes()),
            0);
}

}  // namespace
}  // namespace swarm
