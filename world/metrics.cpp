#include "world/metrics.h"

#include <algorithm>
#include <functional>
#include <sstream>

namespace swarm {

void EpisodeMetrics::Begin(const World& world, int episode) {
  r_ = EpisodeResult{};
  r_.episode = episode;
  r_.agents = world.num_agents();
  tail_.clear();
  tail_.reserve(world.scenario().episode_steps());
  speed_sum_ = distance_sum_ = z_sum_ = 0;
  open_event_ = span_steps_ = 0;
  matching_steps_ = 0;
  spawn_failures_start_ = world.spawn_failures();
  islands_start_ = world.islands().counters();
}

void EpisodeMetrics::Record(const World& world) {
  const SurroundShares s = SurroundSharesOf(world);
  tail_.push_back({s, world.num_components(), world.num_clusters()});
  matching_steps_ += world.num_components() == world.num_clusters();
  ++r_.steps;
  if (r_.first_surround_step < 0 && s.surround >= kSurroundQuorum)
    r_.first_surround_step = world.step();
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
  const int n = world.num_agents();
  double speed = 0, distance = 0, z = 0;
  for (int a = 0; a < n; ++a) {
    const Vec3f target = world.target_positions()[world.agent_target()[a]];
    speed += Norm(world.agent_velocities()[a]);
    distance += Distance(world.agent_positions()[a], target);
    z += world.agent_positions()[a].z - target.z;
  }
  speed_sum_ += speed / n;
  distance_sum_ += distance / n;
  z_sum_ += z / n;
  RecordEvents(world, s.surround, distance / n);
  const RewardTerms& t = world.reward_terms();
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
  r_.closing += mean(t.closing);
  r_.multi_swarm += t.multi_swarm;
}

void EpisodeMetrics::RecordEvents(const World& world, double surround, double distance) {
  auto& events = r_.events;
  if (world.events().scheduled > 0) {
    open_event_ = static_cast<int>(events.size());
    span_steps_ = 0;
    for (int i = 0; i < world.events().scheduled; ++i) events.push_back({world.step()});
  }
  if (events.empty()) return;
  ++span_steps_;
  const bool regrouped = world.num_components() == world.num_clusters();
  // The last events to fire are measured until the next ones fire.
  for (size_t i = open_event_; i < events.size(); ++i) {
    EventResponse& e = events[i];
    const int after = world.step() - e.step;
    if (e.lost_steps < 0 && surround < kSurroundQuorum)
      e.lost_steps = after, e.resurround_steps = -1;
    if (e.resurround_steps < 0 && surround >= kSurroundQuorum) e.resurround_steps = after;
    if (e.ungrouped_steps < 0 && !regrouped) e.ungrouped_steps = after, e.regroup_steps = -1;
    if (e.regroup_steps < 0 && regrouped) e.regroup_steps = after;
    e.surround += (surround - e.surround) / span_steps_;  // running means over the span
    e.target_distance += (distance - e.target_distance) / span_steps_;
  }
}

EpisodeResult EpisodeMetrics::Finish(const World& world) const {
  EpisodeResult r = r_;
  const size_t tail = std::min<size_t>(100, tail_.size());
  // Nothing recorded: the world as it is now.
  SurroundShares mean = tail > 0 ? SurroundShares{} : SurroundSharesOf(world);
  double components = tail > 0 ? 0 : world.num_components();
  double clusters = tail > 0 ? 0 : world.num_clusters();
  for (size_t i = tail_.size() - tail; i < tail_.size(); ++i) {
    mean.too_close += tail_[i].shares.too_close / tail;
    mean.surround += tail_[i].shares.surround / tail;
    mean.too_far += tail_[i].shares.too_far / tail;
    components += static_cast<double>(tail_[i].components) / tail;
    clusters += static_cast<double>(tail_[i].clusters) / tail;
  }
  r.surround_fraction = mean.surround;
  r.too_close_fraction = mean.too_close;
  r.too_far_fraction = mean.too_far;
  r.components_last100 = components;
  r.clusters_last100 = clusters;
  const double n = world.num_agents();
  r.obstacle_collisions_per_agent = r.obstacle_collisions / n;
  r.agent_collisions_per_agent = r.agent_collisions / n;
  if (r.steps > 0) {
    for (double* v : {&r.navigation, &r.organisation, &r.safety, &r.swarm, &r.penalty,
                      &r.multi_swarm, &r.closing})
      *v /= r.steps;
    r.mean_speed = speed_sum_ / r.steps;
    r.mean_target_distance = distance_sum_ / r.steps;
    r.mean_z_offset = z_sum_ / r.steps;
    r.components_match_fraction = static_cast<double>(matching_steps_) / r.steps;
  }
  r.components_end = world.num_components();
  r.component_sizes_end.assign(world.num_components(), 0);
  for (int c : world.component()) ++r.component_sizes_end[c];
  std::sort(r.component_sizes_end.rbegin(), r.component_sizes_end.rend());
  r.agents_per_target_end.assign(world.num_targets(), 0);
  for (int t : world.agent_target()) ++r.agents_per_target_end[t];
  r.spawn_failures = world.spawn_failures() - spawn_failures_start_;
  const auto& c = world.islands().counters();
  const double messages = c.messages - islands_start_.messages;
  if (c.agent_ticks > islands_start_.agent_ticks)
    r.island_messages_per_agent_step = messages / (c.agent_ticks - islands_start_.agent_ticks);
  if (messages > 0) {
    r.island_entries_per_message = (c.entries_sent - islands_start_.entries_sent) / messages;
    r.island_bytes_per_message = (c.bytes_sent - islands_start_.bytes_sent) / messages;
  }
  return r;
}

std::string EpisodeResult::ToJson() const {
  std::ostringstream o;
  auto list = [&](const std::vector<int>& v) {
    o << "[";
    for (size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << v[i];
    o << "]";
  };
  o << "{\"episode\": " << episode << ", \"steps\": " << steps << ", \"agents\": " << agents
    << ", \"surround_fraction\": " << surround_fraction
    << ", \"too_close_fraction\": " << too_close_fraction
    << ", \"too_far_fraction\": " << too_far_fraction
    << ", \"first_surround_step\": " << first_surround_step
    << ", \"obstacle_collisions\": " << obstacle_collisions
    << ", \"agent_collisions\": " << agent_collisions << ", \"exits\": " << exits
    << ", \"obstacle_collisions_per_agent\": " << obstacle_collisions_per_agent
    << ", \"agent_collisions_per_agent\": " << agent_collisions_per_agent
    << ", \"mean_speed\": " << mean_speed << ", \"mean_target_distance\": " << mean_target_distance
    << ", \"mean_z_offset\": " << mean_z_offset
    << ", \"island_messages_per_agent_step\": " << island_messages_per_agent_step
    << ", \"island_entries_per_message\": " << island_entries_per_message
    << ", \"island_bytes_per_message\": " << island_bytes_per_message
    << ", \"components_last100\": " << components_last100
    << ", \"clusters_last100\": " << clusters_last100
    << ", \"components_match_fraction\": " << components_match_fraction
    << ", \"components_end\": " << components_end << ", \"component_sizes_end\": ";
  list(component_sizes_end);
  o << ", \"agents_per_target_end\": ";
  list(agents_per_target_end);
  o << ", \"component_timeline\": [";
  for (size_t i = 0; i < component_timeline.size(); ++i) {
    o << (i ? ", " : "");
    list(component_timeline[i]);
  }
  o << "], \"events\": [";
  for (size_t i = 0; i < events.size(); ++i) {
    const EventResponse& e = events[i];
    o << (i ? ", " : "") << "{\"step\": " << e.step << ", \"lost_steps\": " << e.lost_steps
      << ", \"resurround_steps\": " << e.resurround_steps
      << ", \"ungrouped_steps\": " << e.ungrouped_steps
      << ", \"regroup_steps\": " << e.regroup_steps << ", \"surround\": " << e.surround
      << ", \"target_distance\": " << e.target_distance << "}";
  }
  o << "]";
  o << ", \"mean_rewards\": {\"navigation\": " << navigation
    << ", \"organisation\": " << organisation << ", \"safety\": " << safety
    << ", \"swarm\": " << swarm << ", \"multi_swarm\": " << multi_swarm
    << ", \"penalty\": " << penalty << ", \"closing\": " << closing
    << "}, \"spawn_failures\": " << spawn_failures << "}";
  return o.str();
}

}  // namespace swarm
