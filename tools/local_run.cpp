#include "tools/local_run.h"

#include <google/protobuf/text_format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <thread>

#include "actor/actor.h"
#include "learner/checkpoint.h"
#include "learner/trainer.h"
#include "world/scenario.h"

namespace swarm {
namespace {

// Intake validation: what a fragment must satisfy before it reaches the buffer.
struct Intake {
  std::map<std::string, int64_t> rejected;
  std::map<uint64_t, uint64_t> next_sequence;  // per actor incarnation
  int64_t sequence_gaps = 0;
  std::string Check(const Fragment& f, int obs_size, int act_size, const TrainConfig& config,
                    int64_t version, int max_lag) {
    const Network& net = config.network();
    const size_t n = static_cast<size_t>(f.steps) * f.agents;
    if (f.actor == 0) return "incarnation";
    // Recurrent policies: whole sequences, each with its initial state (h and c per agent).
    const int seq = net.lstm_size() > 0 ? net.sequence_length() : 0;
    const size_t state = seq > 0 ? static_cast<size_t>(f.steps / seq) * f.agents * 2 *
                                       static_cast<size_t>(net.lstm_size())
                                 : 0;
    if (f.steps <= 0 || f.agents <= 0 || f.steps > config.time_horizon() || f.agents > kMaxAgents ||
        f.obs_size != obs_size || f.act_size != act_size || f.parts == 0 || f.part >= f.parts ||
        (seq > 0 && f.steps % seq != 0) || f.initial_state.size() != state ||
        f.obs.size() != (n + f.agents) * obs_size || f.actions.size() != n * act_size ||
        f.logp.size() != n || f.rewards.size() != n || f.dones.size() != n ||
        f.final_obs.size() !=
            static_cast<size_t>(std::count(f.dones.begin(), f.dones.end(), 1)) * obs_size ||
        std::any_of(f.dones.begin(), f.dones.end(), [](uint8_t d) { return d > 1; }))
      return "sizes";
    auto finite = [](const std::vector<float>& v) {
      return std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); });
    };
    if (!finite(f.obs) || !finite(f.actions) || !finite(f.logp) || !finite(f.rewards) ||
        !finite(f.final_obs) || !finite(f.initial_state) || !finite(f.episode_returns))
      return "non-finite";
    auto within = [](const std::vector<float>& v, float bound) {
      return std::all_of(v.begin(), v.end(), [bound](float x) { return std::abs(x) <= bound; });
    };
    if (!within(f.actions, kMaxAction) || !within(f.rewards, kMaxReward) ||
        !within(f.obs, kMaxObservation) || !within(f.final_obs, kMaxObservation) ||
        !within(f.logp, kMaxLogp))
      return "range";
    // Sequence numbers: a repeat or an old one is dropped; a gap (parts lost on the way) is
    // counted and the fragment kept.
    auto [it, fresh] = next_sequence.try_emplace(f.actor, f.sequence);
    if (!fresh && f.sequence < it->second) return "sequence";
    if (!fresh && f.sequence > it->second) ++sequence_gaps;
    it->second = f.sequence + 1;
    if (f.policy_version > version || version - f.policy_version > max_lag) return "policy-lag";
    return "";
  }
  static constexpr int kMaxAgents = 1 << 16;
  // Sampled actions are Gaussian around a mean in about [-1, 1] with a standard deviation
  // below e^2; rewards per step are sums of a few O(1) terms and penalties.
  static constexpr float kMaxAction = 100, kMaxReward = 1e4f, kMaxObservation = 1e6f,
                         kMaxLogp = 1e4f;
};

void DrawCurves(const std::string& run_dir) {
  const std::string csv = run_dir + "/metrics.csv", png = run_dir + "/curves.png";
  const std::string gp = run_dir + "/curves.gp";
  std::ofstream s(gp);
  s << "set terminal pngcairo size 1400,900 font ',11' noenhanced\nset output '" << png << "'\n"
    << "set datafile separator ','\nset key off\nset grid\nset xlabel 'agent-steps (millions)'\n"
    << "set multiplot layout 2,2 title 'training curves (cf. the paper, Fig. 5)'\n";
  const char* panels[4][2] = {{"2", "mean cumulative reward (MCR)"},
                              {"3", "value loss"},
                              {"4", "policy loss"},
                              {"5", "entropy"}};
  for (auto& p : panels)
    s << "set title '" << p[1] << "'\nplot '" << csv << "' every ::1 u ($1/1e6):" << p[0]
      << " w l lw 2\n";
  s << "unset multiplot\n";
  s.close();
  if (std::system(("gnuplot '" + gp + "' 2>/dev/null").c_str()) != 0)
    std::fprintf(stderr, "swarm_learner: could not draw %s (is gnuplot-nox installed?)\n",
                 png.c_str());
  std::filesystem::remove(gp);
}

}  // namespace

LocalRunResult RunLearner(const TrainConfig& config, const Scenario& scenario,
                          const LocalRunOptions& opt, const LearnerLink& link) {
  LocalRunResult result;
  auto fail = [&](const std::string& why) {
    result.ok = false;
    result.error = why;
    return result;
  };
  const bool files = !opt.run_dir.empty();
  const int64_t total = opt.steps;
  if (files) std::filesystem::create_directories(opt.run_dir);
  const int obs_size = link.obs_size, act_size = link.act_size;
  const std::unique_ptr<Trainer> owned = MakeTrainer(config, obs_size, act_size, config.seed());
  Trainer& trainer = *owned;
  Transport& transport = *link.transport;
  int64_t steps = 0, episodes = 0;
  double wall_before = 0;
  if (opt.resume) {
    const std::string path = files ? LatestCheckpoint(opt.run_dir) : "";
    if (path.empty()) return fail("--resume: no checkpoint in " + opt.run_dir);
    try {
      const CheckpointState st = ReadCheckpoint(path);
      if (!trainer.LoadState(st))
        return fail(path +
                    ": checkpoint does not match this config and scenario (network or "
                    "observation sizes differ)");
      steps = st.steps(), episodes = st.episodes(), wall_before = st.wall_seconds();
      if (!opt.quiet)
        std::fprintf(stderr, "swarm_learner: resumed from %s at %lld steps, update %lld\n",
                     path.c_str(), static_cast<long long>(steps),
                     static_cast<long long>(trainer.updates()));
    } catch (const CheckpointError& e) {
      return fail(e.what());
    }
  }
  std::ofstream csv;
  if (files) {
    std::string text;
    google::protobuf::TextFormat::PrintToString(config, &text);
    std::ofstream(opt.run_dir + "/config.pbtxt") << text;
    google::protobuf::TextFormat::PrintToString(scenario, &text);
    std::ofstream(opt.run_dir + "/scenario.pbtxt") << text;
    const std::string csv_path = opt.run_dir + "/metrics.csv";
    const bool new_csv = !opt.resume || !std::filesystem::exists(csv_path);
    csv.open(csv_path, new_csv ? std::ios::trunc : std::ios::app);
    if (new_csv)
      csv << "step,mcr,value_loss,policy_loss,entropy,kl,clip_fraction,explained_variance,"
             "samples_per_s,policy_lag,rejected,updates,actors,incarnations\n";
  }
  // Each actor's share of a buffer: the actors of a synchronous or in-process run, else
  // those alive now.
  std::set<uint64_t> incarnations, live;
  auto publish = [&] {
    const int64_t actors = std::max<int64_t>(1, link.heartbeats && !config.synchronous()
                                                    ? static_cast<int64_t>(live.size())
                                                    : link.sync_actors);
    std::shared_ptr<PolicySnapshot> s = trainer.Snapshot();
    s->fragment_samples = (config.buffer_size() + actors - 1) / actors;
    transport.PublishPolicy(std::move(s));
  };
  publish();
  if (link.start) link.start(steps);

  Intake intake;
  std::deque<float> recent_returns;
  // Synchronous mode: each actor's parts of the current version, until every actor is in.
  std::map<uint64_t, std::vector<Fragment>> sync_pending;
  const auto start = std::chrono::steady_clock::now();
  auto last_update = start, last_poll = start;
  int64_t steps_at_last = steps, rejected_total = 0;
  double lag_sum = 0;
  int lag_count = 0;
  const bool tty = isatty(2);
  int exit_code = 0;
  auto checkpoint = [&](double elapsed) {
    CheckpointState st;
    st.set_run_id(opt.run_dir);
    *st.mutable_config() = config;
    *st.mutable_scenario() = scenario;
    trainer.SaveState(&st);
    st.set_steps(steps);
    st.set_episodes(episodes);
    st.set_wall_seconds(wall_before + elapsed);
    try {
      return WriteCheckpoint(opt.run_dir, st, config.keep_checkpoints());
    } catch (const CheckpointError& e) {
      std::fprintf(stderr, "\nswarm_learner: %s\n", e.what());
      exit_code = 1;
      return std::string();
    }
  };
  // Rejections by reason: the intake's and the transport's.
  auto rejected = [&] {
    std::map<std::string, int64_t> all = intake.rejected;
    for (const auto& [why, n] : transport.Rejected()) all[why] += n;
    return all;
  };
  // Who is alive (heartbeats), with a line for each actor that joins or goes.
  auto poll_actors = [&] {
    if (!link.heartbeats) return;
    std::set<uint64_t> now;
    for (const ActorInfo& a : transport.Actors()) now.insert(a.actor);
    for (uint64_t a : now)
      if (!live.count(a) && !opt.quiet)
        std::fprintf(stderr, "%sswarm_learner: actor %016llx joined (%zu live)\n", tty ? "\n" : "",
                     static_cast<unsigned long long>(a), now.size());
    for (uint64_t a : live)
      if (!now.count(a) && !opt.quiet)
        std::fprintf(stderr,
                     "%sswarm_learner: actor %016llx gone (no heartbeat for %llds; %zu live)\n",
                     tty ? "\n" : "", static_cast<unsigned long long>(a),
                     static_cast<long long>(link.heartbeat_timeout_s), now.size());
    live = std::move(now);
  };
  auto write_status = [&](double elapsed) {
    if (!files) return;
    // status.json: what a healthcheck or a test reads; replaced atomically.
    const std::string path = opt.run_dir + "/status.json", tmp = path + ".tmp";
    std::ofstream s(tmp, std::ios::trunc);
    s << "{\"steps\": " << steps << ", \"updates\": " << trainer.updates()
      << ", \"version\": " << trainer.version() << ", \"elapsed_s\": " << elapsed
      << ", \"live_actors\": " << live.size() << ", \"incarnations\": " << incarnations.size()
      << ", \"sequence_gaps\": " << intake.sequence_gaps << ", \"weights_finite\": "
      << (std::ranges::all_of(trainer.Weights(), [](float w) { return std::isfinite(w); })
              ? "true"
              : "false")
      << ", \"rejected\": {";
    bool first = true;
    for (const auto& [why, n] : rejected()) {
      s << (first ? "" : ", ") << "\"" << why << "\": " << n;
      first = false;
    }
    s << "}}\n";
    s.close();
    std::filesystem::rename(tmp, path);
  };
  poll_actors();
  write_status(0);
  Fragment f;  // reused: a transport that copies into it keeps its memory
  while (steps < total && !(opt.stop && opt.stop->load())) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_poll > std::chrono::seconds(1)) {
      poll_actors();
      last_poll = now;
      write_status(std::chrono::duration<double>(now - start).count());
    }
    if (!transport.Take(&f, std::chrono::milliseconds(200))) continue;
    const std::string why = intake.Check(f, obs_size, act_size, config, trainer.version(),
                                         config.synchronous() ? 0 : config.max_policy_lag());
    if (!why.empty()) {
      ++intake.rejected[why];
      ++rejected_total;
      continue;
    }
    incarnations.insert(f.actor);
    auto count_episodes = [&](const Fragment& frag) {
      for (float r : frag.episode_returns) {
        recent_returns.push_back(r);
        if (recent_returns.size() > 100) recent_returns.pop_front();
        ++episodes;
      }
    };
    if (!config.synchronous()) count_episodes(f);
    lag_sum += trainer.version() - f.policy_version;
    ++lag_count;
    bool ready;
    if (config.synchronous()) {
      // One whole fragment from every actor per version, added in actor order: reproducible.
      std::vector<Fragment>& parts = sync_pending[f.actor];
      parts.push_back(std::move(f));
      int complete = 0;
      for (const auto& [id, p] : sync_pending) complete += p.size() == p.front().parts;
      ready = complete == link.sync_actors;
      if (ready) {
        for (auto& [id, frags] : sync_pending)
          for (Fragment& frag : frags) {
            count_episodes(frag);
            trainer.Add(frag);
            steps += static_cast<int64_t>(frag.steps) * frag.agents;
          }
        sync_pending.clear();
      }
    } else {
      trainer.Add(f);
      steps += static_cast<int64_t>(f.steps) * f.agents;
      ready = trainer.Ready();
    }
    if (!ready) continue;
    const UpdateStats u = trainer.Update(std::min(1.0, static_cast<double>(steps) / total));
    publish();
    const auto after = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(after - start).count();
    const double rate = (steps - steps_at_last) /
                        std::max(1e-9, std::chrono::duration<double>(after - last_update).count());
    last_update = after;
    steps_at_last = steps;
    double mcr = 0;
    for (float r : recent_returns) mcr += r;
    mcr = recent_returns.empty() ? std::nan("") : mcr / recent_returns.size();
    const double lag = lag_count ? lag_sum / lag_count : 0;
    lag_sum = 0, lag_count = 0;
    result.mcr.push_back(mcr);
    const size_t actors_now = link.heartbeats ? live.size() : static_cast<size_t>(link.sync_actors);
    if (files)
      csv << steps << "," << mcr << "," << u.value_loss << "," << u.policy_loss << "," << u.entropy
          << "," << u.approx_kl << "," << u.clip_fraction << "," << u.explained_variance << ","
          << rate << "," << lag << "," << rejected_total << "," << trainer.updates() << ","
          << actors_now << "," << incarnations.size() << "\n";
    if (files) csv.flush();
    if (!opt.quiet) {
      const double eta = (total - steps) / std::max(1.0, steps / std::max(elapsed, 1e-9));
      std::fprintf(stderr,
                   "%supdate %lld  steps %lld/%lld  %.0f samples/s  MCR %.1f  VL %.3f  PL %.4f  "
                   "H %.2f  KL %.4f  clip %.2f  EV %.2f  lag %.1f  actors %zu  rejected %lld  "
                   "ETA %.0fs%s",
                   tty ? "\r" : "", static_cast<long long>(trainer.updates()),
                   static_cast<long long>(steps), static_cast<long long>(total), rate, mcr,
                   u.value_loss, u.policy_loss, u.entropy, u.approx_kl, u.clip_fraction,
                   u.explained_variance, lag, actors_now, static_cast<long long>(rejected_total),
                   eta, tty ? "   " : "\n");
    }
    if (files && trainer.updates() % config.checkpoint_every() == 0) checkpoint(elapsed);
    write_status(elapsed);
  }
  if (link.stop) link.stop();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (files) {
    result.checkpoint = checkpoint(elapsed);
    write_status(elapsed);
    csv.close();
    DrawCurves(opt.run_dir);
  }
  result.rejected = rejected();
  if (!opt.quiet) {
    std::fprintf(stderr,
                 "%sswarm_learner: %lld steps, %lld updates, %lld episodes in %.0fs; "
                 "checkpoint %s; fragments from %zu actors; rejected: %lld",
                 tty ? "\n" : "", static_cast<long long>(steps),
                 static_cast<long long>(trainer.updates()), static_cast<long long>(episodes),
                 elapsed, result.checkpoint.c_str(), incarnations.size(),
                 static_cast<long long>(rejected_total));
    for (const auto& [why, n] : result.rejected)
      std::fprintf(stderr, " %s=%lld", why.c_str(), static_cast<long long>(n));
    std::fprintf(stderr, "\n");
  }
  result.steps = steps;
  result.updates = trainer.updates();
  result.episodes = episodes;
  result.incarnations = static_cast<int>(incarnations.size());
  result.weights = trainer.Weights();
  if (exit_code != 0) result.ok = false, result.error = "checkpoint write failed";
  return result;
}

LocalRunResult TrainLocal(const TrainConfig& config, const Scenario& scenario,
                          const LocalRunOptions& opt) {
  // One fragment in flight per actor: a deeper queue only adds policy lag.
  InProcessTransport transport(opt.actors);
  std::vector<std::unique_ptr<Actor>> actors;
  std::vector<std::thread> threads;
  std::atomic<bool> actor_stop{false};
  LearnerLink link;
  link.transport = &transport;
  link.sync_actors = opt.actors;
  link.obs_size = ObservationSize(scenario);
  link.act_size = 3;
  if (opt.make_env) {
    const std::unique_ptr<VectorEnv> probe = opt.make_env(0);
    link.obs_size = probe->obs_size(), link.act_size = probe->act_size();
  }
  link.start = [&](int64_t steps) {
    Rng ids(config.seed() * 7919 + 17);
    for (int i = 0; i < opt.actors; ++i) {
      const uint64_t incarnation = ids.Next();
      const uint64_t seed = config.seed() * 1000003ULL + i * 7877ULL + steps;
      actors.push_back(
          opt.make_env
              ? std::make_unique<Actor>(opt.make_env(seed), config, incarnation, seed, &transport)
              : std::make_unique<Actor>(scenario, config, incarnation, seed, &transport));
    }
    for (auto& a : actors) threads.emplace_back([&a, &actor_stop] { a->Run(actor_stop); });
  };
  link.stop = [&] {
    actor_stop = true;
    transport.Close();
    for (auto& t : threads) t.join();
    threads.clear();
  };
  LocalRunResult r = RunLearner(config, scenario, opt, link);
  if (!threads.empty()) link.stop();  // the run failed before its loop
  return r;
}

}  // namespace swarm
