#include "world/metrics.h"

#include <algorithm>
#include <functional>
#include <sstream>

namespace swarm {

SurroundShares SurroundSharesOf(const World& world) {
  const float ds = world.scenario().sensing().safe_distance();
  const float dc = world.scenario().sensing().comm_radius();
  int close = 0, far = 0;
  for (int a = 0; a < world.num_agents(); ++a) {
    const float d =
        Distance(world.agent_positions()[a], world.target_positions()[world.agent_target()[a]]);
    close += d < ds;
    far += d > dc;
  }
  const double n = world.num_agents();
  return {close / n, (n - close - far) / n, far / n};
}

double SurroundFraction(const World& world) { return SurroundSharesOf(world).surround; }

void EpisodeMetrics::Begin(const World& world, int episode) {
  r_ = EpisodeResult{};
  r_.episode = episode;
  surround_.clear();
  surround_.reserve(world.scenario().episode_steps());
  spawn_failures_start_ = world.spawn_failures();
}

void EpisodeMetrics::Record(const World& world) {
  const SurroundShares s = SurroundSharesOf(world);
  surround_.push_back(s);
  ++r_.steps;
  if (r_.first_surround_step < 0 && s.surround >= 0.8) r_.first_surround_step = world.step();
  if (world.step() % 50 == 0) {
    std::vector<int> row(1 + world.num_components(), 0);
    row[0] = world.step();
    for (int c : world.component()) ++row[1 + c];
    std::sort(row.begin() + 1, row.end(), std::greater<int>());
    r_.component_timeline.push_back(std::move(row));
  }
  const StepEvents& e = world.events();
  r_.obstacle_collisions += e.obstacle_collisions;
  r_.agent_collisions += e.agent_collisions;
  r_.exits += e.exits;
  const RewardTerms& t = world.reward_terms();
  const int n = world.num_agents();
  auto mean = [n](const std::vector<float>& v) {
    double sum = 0;
    for (float x : v) sum += x;
    return sum / n;
  };
  r_.navigation += mean(t.navigation);
  r_.organisation += mean(t.organisation);
  r_.safety += mean(t.safety);
  r_.swarm += mean(t.swarm);
  r_.penalty += mean(t.penalty);
  r_.multi_swarm += t.multi_swarm;
}

EpisodeResult EpisodeMetrics::Finish(const World& world) const {
  EpisodeResult r = r_;
  const size_t tail = std::min<size_t>(100, surround_.size());
  SurroundShares mean = tail > 0 ? SurroundShares{} : SurroundSharesOf(world);
  for (size_t i = surround_.size() - tail; i < surround_.size(); ++i) {
    mean.too_close += surround_[i].too_close / tail;
    mean.surround += surround_[i].surround / tail;
    mean.too_far += surround_[i].too_far / tail;
  }
  r.surround_fraction = mean.surround;
  r.too_close_fraction = mean.too_close;
  r.too_far_fraction = mean.too_far;
  if (r.steps > 0)
    for (double* v :
         {&r.navigation, &r.organisation, &r.safety, &r.swarm, &r.penalty, &r.multi_swarm})
      *v /= r.steps;
  r.components_end = world.num_components();
  r.component_sizes_end.assign(world.num_components(), 0);
  for (int c : world.component()) ++r.component_sizes_end[c];
  std::sort(r.component_sizes_end.rbegin(), r.component_sizes_end.rend());
  r.agents_per_target_end.assign(world.num_targets(), 0);
  for (int t : world.agent_target()) ++r.agents_per_target_end[t];
  r.spawn_failures = world.spawn_failures() - spawn_failures_start_;
  return r;
}

std::string EpisodeResult::ToJson() const {
  std::ostringstream o;
  auto list = [&](const std::vector<int>& v) {
    o << "[";
    for (size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << v[i];
    o << "]";
  };
  o << "{\"episode\": " << episode << ", \"steps\": " << steps
    << ", \"surround_fraction\": " << surround_fraction
    << ", \"too_close_fraction\": " << too_close_fraction
    << ", \"too_far_fraction\": " << too_far_fraction
    << ", \"first_surround_step\": " << first_surround_step
    << ", \"obstacle_collisions\": " << obstacle_collisions
    << ", \"agent_collisions\": " << agent_collisions << ", \"exits\": " << exits
    << ", \"components_end\": " << components_end << ", \"component_sizes_end\": ";
  list(component_sizes_end);
  o << ", \"agents_per_target_end\": ";
  list(agents_per_target_end);
  o << ", \"component_timeline\": [";
  for (size_t i = 0; i < component_timeline.size(); ++i) {
    o << (i ? ", " : "");
    list(component_timeline[i]);
  }
  o << "]";
  o << ", \"mean_rewards\": {\"navigation\": " << navigation
    << ", \"organisation\": " << organisation << ", \"safety\": " << safety
    << ", \"swarm\": " << swarm << ", \"multi_swarm\": " << multi_swarm
    << ", \"penalty\": " << penalty << "}, \"spawn_failures\": " << spawn_failures << "}";
  return o.str();
}

}  // namespace swarm
