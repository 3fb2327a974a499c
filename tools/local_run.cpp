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
  std::string Check(const Fragment& f, int obs_size, int act_size, const Network& net,
                    int64_t version, int max_lag) {
    const size_t n = static_cast<size_t>(f.steps) * f.agents;
    // Recurrent policies: whole sequences, each with its initial state (h and c per agent).
    const int seq = net.lstm_size() > 0 ? net.sequence_length() : 0;
    const size_t state = seq > 0 ? static_cast<size_t>(f.steps / seq) * f.agents * 2 *
                                       static_cast<size_t>(net.lstm_size())
                                 : 0;
    if (f.steps <= 0 || f.agents <= 0 || f.obs_size != obs_size || f.act_size != act_size ||
        (seq > 0 && f.steps % seq != 0) || f.initial_state.size() != state ||
        f.obs.size() != (n + f.agents) * obs_size || f.actions.size() != n * act_size ||
        f.logp.size() != n || f.rewards.size() != n || f.dones.size() != n ||
        f.final_obs.size() !=
            static_cast<size_t>(std::count(f.dones.begin(), f.dones.end(), 1)) * obs_size)
      return "sizes";
    auto finite = [](const std::vector<float>& v) {
      return std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); });
    };
    if (!finite(f.obs) || !finite(f.actions) || !finite(f.logp) || !finite(f.rewards) ||
        !finite(f.final_obs) || !finite(f.initial_state))
      return "non-finite";
    if (version - f.policy_version > max_lag) return "policy-lag";
    return "";
  }
};

void DrawCurves(const std::string& run_dir) {
  const std::string csv = run_dir + "/metrics.csv", png = run_dir + "/curves.png";
  const std::string gp = run_dir + "/curves.gp";
  std::ofstream s(gp);
  s << "set terminal pngcairo size 1400,900 font ',11' noenhanced\nset output '" << png << "'\n"
    << "set datafile separator ','\nset key off\nset grid\nset xlabel 'agent-steps'\n"
    << "set multiplot layout 2,2 title 'training curves (cf. the paper, Fig. 5)'\n";
  const char* panels[4][2] = {{"2", "mean cumulative reward (MCR)"},
                              {"3", "value loss"},
                              {"4", "policy loss"},
                              {"5", "entropy"}};
  for (auto& p : panels)
    s << "set title '" << p[1] << "'\nplot '" << csv << "' every ::1 u 1:" << p[0] << " w l lw 2\n";
  s << "unset multiplot\n";
  s.close();
  if (std::system(("gnuplot '" + gp + "' 2>/dev/null").c_str()) != 0)
    std::fprintf(stderr, "swarm_learner: could not draw %s (is gnuplot-nox installed?)\n",
                 png.c_str());
  std::filesystem::remove(gp);
}

}  // namespace

LocalRunResult TrainLocal(const TrainConfig& config, const Scenario& scenario,
                          const LocalRunOptions& opt) {
  LocalRunResult result;
  auto fail = [&](const std::string& why) {
    result.ok = false;
    result.error = why;
    return result;
  };
  const bool files = !opt.run_dir.empty();
  const int64_t total = opt.steps;
  if (files) std::filesystem::create_directories(opt.run_dir);
  int obs_size = ObservationSize(scenario), act_size = 3;
  if (opt.make_env) {
    const std::unique_ptr<VectorEnv> probe = opt.make_env(0);
    obs_size = probe->obs_size(), act_size = probe->act_size();
  }
  const std::unique_ptr<Trainer> owned = MakeTrainer(config, obs_size, act_size, config.seed());
  Trainer& trainer = *owned;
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
             "samples_per_s,policy_lag,rejected,updates\n";
  }
  // One fragment in flight per actor: a deeper queue only adds policy lag.
  InProcessTransport transport(opt.actors);
  transport.PublishPolicy(trainer.Snapshot());
  std::vector<std::unique_ptr<Actor>> actors;
  std::vector<std::thread> threads;
  std::atomic<bool> actor_stop{false};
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

  Intake intake;
  std::deque<float> recent_returns;
  std::map<uint64_t, Fragment> sync_pending;
  const auto start = std::chrono::steady_clock::now();
  auto last_update = start;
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
  while (steps < total && !(opt.stop && opt.stop->load())) {
    Fragment f;
    if (!transport.Take(&f, std::chrono::milliseconds(200))) continue;
    const std::string why = intake.Check(f, obs_size, act_size, config.network(), trainer.version(),
                                         config.synchronous() ? 0 : config.max_policy_lag());
    if (!why.empty()) {
      ++intake.rejected[why];
      ++rejected_total;
      continue;
    }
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
      // One fragment from every actor per version, added in actor order: reproducible.
      sync_pending[f.actor] = std::move(f);
      ready = static_cast<int>(sync_pending.size()) == opt.actors;
      if (ready) {
        for (auto& [id, frag] : sync_pending) {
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
    transport.PublishPolicy(trainer.Snapshot());
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - start).count();
    const double rate = (steps - steps_at_last) /
                        std::max(1e-9, std::chrono::duration<double>(now - last_update).count());
    last_update = now;
    steps_at_last = steps;
    double mcr = 0;
    for (float r : recent_returns) mcr += r;
    mcr = recent_returns.empty() ? std::nan("") : mcr / recent_returns.size();
    const double lag = lag_count ? lag_sum / lag_count : 0;
    lag_sum = 0, lag_count = 0;
    result.mcr.push_back(mcr);
    if (files)
      csv << steps << "," << mcr << "," << u.value_loss << "," << u.policy_loss << "," << u.entropy
          << "," << u.approx_kl << "," << u.clip_fraction << "," << u.explained_variance << ","
          << rate << "," << lag << "," << rejected_total << "," << trainer.updates() << "\n";
    if (files) csv.flush();
    if (!opt.quiet) {
      const double eta = (total - steps) / std::max(1.0, steps / std::max(elapsed, 1e-9));
      std::fprintf(stderr,
                   "%supdate %lld  steps %lld/%lld  %.0f samples/s  MCR %.1f  VL %.3f  PL %.4f  "
                   "H %.2f  KL %.4f  clip %.2f  EV %.2f  lag %.1f  rejected %lld  ETA %.0fs%s",
                   tty ? "\r" : "", static_cast<long long>(trainer.updates()),
                   static_cast<long long>(steps), static_cast<long long>(total), rate, mcr,
                   u.value_loss, u.policy_loss, u.entropy, u.approx_kl, u.clip_fraction,
                   u.explained_variance, lag, static_cast<long long>(rejected_total), eta,
                   tty ? "   " : "\n");
    }
    if (files && trainer.updates() % config.checkpoint_every() == 0) checkpoint(elapsed);
  }
  actor_stop = true;
  transport.Close();
  for (auto& t : threads) t.join();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (files) {
    result.checkpoint = checkpoint(elapsed);
    csv.close();
    DrawCurves(opt.run_dir);
  }
  if (!opt.quiet) {
    std::fprintf(stderr,
                 "%sswarm_learner: %lld steps, %lld updates, %lld episodes in %.0fs; "
                 "checkpoint %s; rejected fragments: %lld",
                 tty ? "\n" : "", static_cast<long long>(steps),
                 static_cast<long long>(trainer.updates()), static_cast<long long>(episodes),
                 elapsed, result.checkpoint.c_str(), static_cast<long long>(rejected_total));
    for (const auto& [why, n] : intake.rejected)
      std::fprintf(stderr, " %s=%lld", why.c_str(), static_cast<long long>(n));
    std::fprintf(stderr, "\n");
  }
  result.steps = steps;
  result.updates = trainer.updates();
  result.episodes = episodes;
  result.rejected = intake.rejected;
  result.weights = trainer.Weights();
  if (exit_code != 0) result.ok = false, result.error = "checkpoint write failed";
  return result;
}

}  // namespace swarm
