#include "learner/loop.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <optional>
#include <set>

#include "learner/checkpoint.h"
#include "learner/intake.h"
#include "learner/run_log.h"

namespace swarm {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// The loop's state between its steps; Run() is the loop itself.
class LearnerLoop {
 public:
  LearnerLoop(const TrainConfig& config, const Scenario& scenario, Trainer* trainer,
              LearnerChannel* channel, const LearnerOptions& opt)
      : config_(config),
        scenario_(scenario),
        trainer_(*trainer),
        channel_(*channel),
        opt_(opt),
        intake_(config, opt.obs_size, opt.act_size) {}

  LearnerResult Run() {
    if (opt_.resume && !Resume()) return result_;  // the run directory untouched
    log_.emplace(opt_.run_dir, config_, scenario_, opt_.resume);
    Publish();
    if (opt_.on_start) opt_.on_start(steps_);
    start_ = last_update_ = last_poll_ = Clock::now();
    steps_at_last_ = steps_;
    PollActors();
    log_->Write(Status(0), true);
    Fragment f;  // reused: a channel that copies into it keeps its memory
    while (steps_ < opt_.steps && !(opt_.stop && opt_.stop->load())) {
      if (Clock::now() - last_poll_ > std::chrono::seconds(1)) {
        last_poll_ = Clock::now();
        PollActors();
      }
      if (log_->WriteDue()) log_->Write(Status(Elapsed()));
      if (!channel_.Take(&f, std::chrono::milliseconds(200))) continue;
      if (intake_.Check(f, trainer_.version()) != Rejection::kNone) continue;
      if (!Accept(f)) continue;
      const UpdateStats u = trainer_.Update(Progress());
      Publish();
      Logged(u);
      if (log_->files() && trainer_.updates() % config_.checkpoint_every() == 0) Checkpoint();
    }
    if (opt_.on_stop) opt_.on_stop();
    return Finish();
  }

 private:
  bool Resume();
  void Publish();
  void PollActors();
  bool Accept(const Fragment& f);
  void AddToTrainer(const Fragment& f);
  void CountEpisodes(const Fragment& f);
  void Logged(const UpdateStats& u);
  bool Checkpoint();
  RunStatus Status(double elapsed) const;
  std::map<std::string, int64_t> Rejected() const;
  LearnerResult Finish();
  double Elapsed() const { return Seconds(Clock::now() - start_); }
  // The run's progress, 0-1: what the schedules and the mixture stages go by.
  double Progress() const {
    return opt_.steps > 0 ? std::min(1.0, static_cast<double>(steps_) / opt_.steps) : 0.0;
  }

  const TrainConfig& config_;
  const Scenario& scenario_;
  Trainer& trainer_;
  LearnerChannel& channel_;
  const LearnerOptions& opt_;
  Intake intake_;
  std::optional<RunLog> log_;  // opened once a resume has succeeded
  LearnerResult result_;
  int64_t steps_ = 0, episodes_ = 0, steps_at_last_ = 0;
  double wall_before_ = 0, lag_sum_ = 0;
  int lag_count_ = 0;
  int64_t checkpoint_failures_ = 0;
  std::deque<float> recent_returns_;
  // Synchronous mode: each actor's parts of the current version, until every actor is in.
  std::map<uint64_t, std::vector<Fragment>> sync_pending_;
  std::set<uint64_t> incarnations_, live_;
  Clock::time_point start_, last_update_, last_poll_;
};

bool LearnerLoop::Resume() {
  const std::string path = opt_.run_dir.empty() ? "" : LatestCheckpoint(opt_.run_dir);
  result_.ok = false;
  if (path.empty()) {
    result_.error = "--resume: no checkpoint in " + opt_.run_dir;
    return false;
  }
  try {
    const CheckpointState st = ReadCheckpoint(path);
    if (!trainer_.LoadState(st)) {
      result_.error = path +
                      ": checkpoint does not match this config and scenario (network or "
                      "observation sizes differ)";
      return false;
    }
    steps_ = st.steps(), episodes_ = st.episodes(), wall_before_ = st.wall_seconds();
    spdlog::info("resumed from {} at {} steps, update {}", path, steps_, trainer_.updates());
    result_.checkpoint = path;
  } catch (const CheckpointError& e) {
    result_.error = e.what();
    return false;
  }
  result_.ok = true;
  return true;
}

// Each actor's share of a buffer: the actors of a synchronous or in-process run, else those
// alive now.
void LearnerLoop::Publish() {
  const int64_t actors = std::max<int64_t>(1, opt_.heartbeats && !config_.synchronous()
                                                  ? static_cast<int64_t>(live_.size())
                                                  : opt_.sync_actors);
  std::shared_ptr<PolicySnapshot> s = trainer_.Snapshot();
  s->fragment_samples = (config_.buffer_size() + actors - 1) / actors;
  s->progress = static_cast<float>(Progress());
  channel_.PublishPolicy(std::move(s));
}

// Who is alive (heartbeats), with a line for each actor that joins or goes.
void LearnerLoop::PollActors() {
  if (!opt_.heartbeats) return;
  std::set<uint64_t> now;
  for (const ActorStatus& a : channel_.Actors()) now.insert(a.actor);
  for (uint64_t a : now)
    if (!live_.count(a)) spdlog::info("actor {:016x} joined ({} live)", a, now.size());
  for (uint64_t a : live_)
    if (!now.count(a))
      spdlog::warn("actor {:016x} gone (no heartbeat for {}s; {} live)", a,
                   LearnerChannel::kActorTimeout.count(), now.size());
  live_ = std::move(now);
}

void LearnerLoop::CountEpisodes(const Fragment& f) {
  for (float r : f.episode_returns) {
    recent_returns_.push_back(r);
    if (recent_returns_.size() > 100) recent_returns_.pop_front();
    ++episodes_;
  }
}

void LearnerLoop::AddToTrainer(const Fragment& f) {
  trainer_.Add(f);
  steps_ += static_cast<int64_t>(f.steps) * f.agents;
}

// Takes a fragment that passed intake; true when an update is due. By reference: the loop's
// fragment keeps its memory for the next sample.
bool LearnerLoop::Accept(const Fragment& f) {
  incarnations_.insert(f.actor);
  lag_sum_ += trainer_.version() - f.policy_version;
  ++lag_count_;
  if (!config_.synchronous()) {
    CountEpisodes(f);
    AddToTrainer(f);
    return trainer_.Ready();
  }
  // One whole fragment from every actor per version, added in actor order: reproducible.
  std::vector<Fragment>& parts = sync_pending_[f.actor];
  parts.push_back(f);
  int complete = 0;
  for (const auto& [id, p] : sync_pending_) complete += p.size() == p.front().parts;
  if (complete != opt_.sync_actors) return false;
  for (auto& [id, frags] : sync_pending_)
    for (const Fragment& frag : frags) {
      CountEpisodes(frag);
      AddToTrainer(frag);
    }
  sync_pending_.clear();
  return true;
}

// The update's row of metrics.csv and the progress line.
void LearnerLoop::Logged(const UpdateStats& u) {
  const auto now = Clock::now();
  MetricsRow row;
  row.steps = steps_, row.total_steps = opt_.steps, row.updates = trainer_.updates();
  row.stats = u;
  row.elapsed_s = Seconds(now - start_);
  row.samples_per_s = (steps_ - steps_at_last_) / std::max(1e-9, Seconds(now - last_update_));
  last_update_ = now;
  steps_at_last_ = steps_;
  double mcr = 0;
  for (float r : recent_returns_) mcr += r;
  row.mcr = recent_returns_.empty() ? std::nan("") : mcr / recent_returns_.size();
  row.policy_lag = lag_count_ ? lag_sum_ / lag_count_ : 0;
  lag_sum_ = 0, lag_count_ = 0;
  row.rejected = intake_.rejected_total();
  row.actors = opt_.heartbeats ? live_.size() : static_cast<size_t>(opt_.sync_actors);
  row.incarnations = incarnations_.size();
  result_.mcr.push_back(row.mcr);
  if (result_.mcr.size() >= 2 * kMcrKept)  // a long run's would grow without bound
    result_.mcr.erase(result_.mcr.begin(), result_.mcr.end() - kMcrKept);
  log_->AddRow(row);
  if (!log_->ProgressDue(row)) return;
  row.rejected_by = Rejected();
  log_->Progress(row);
}

// A checkpoint that cannot be written (a full disk) leaves the previous one in place, and
// the run goes on: it says which checkpoint a resume would start from, counts the failure
// in status.json and tries again at the next one. Whether this one was written.
bool LearnerLoop::Checkpoint() {
  CheckpointState st;
  st.set_run_id(opt_.run_dir);
  *st.mutable_config() = config_;
  *st.mutable_scenario() = scenario_;
  trainer_.SaveState(&st);
  st.set_steps(steps_);
  st.set_episodes(episodes_);
  st.set_wall_seconds(wall_before_ + Elapsed());
  bool written = true;
  try {
    result_.checkpoint = WriteCheckpoint(opt_.run_dir, st, config_.keep_checkpoints());
  } catch (const CheckpointError& e) {
    written = false;
    ++checkpoint_failures_;
    spdlog::error("checkpoint of update {} not written: {}; {}", trainer_.updates(), e.what(),
                  result_.checkpoint.empty() ? std::string("there is no earlier checkpoint")
                                             : "the previous one is kept: " + result_.checkpoint);
  }
  log_->Write(Status(Elapsed()), true);
  return written;
}

// Rejections by reason: the intake's and the channel's.
std::map<std::string, int64_t> LearnerLoop::Rejected() const {
  std::map<std::string, int64_t> all = intake_.Rejected();
  for (const auto& [why, n] : channel_.Rejected()) all[why] += n;
  return all;
}

RunStatus LearnerLoop::Status(double elapsed) const {
  RunStatus s;
  s.steps = steps_, s.updates = trainer_.updates(), s.version = trainer_.version();
  s.elapsed_s = elapsed;
  s.live_actors = live_.size(), s.incarnations = incarnations_.size();
  s.sequence_gaps = intake_.sequence_gaps();
  s.checkpoint = result_.checkpoint, s.checkpoint_failures = checkpoint_failures_;
  s.weights_finite =
      std::ranges::all_of(trainer_.Weights(), [](float w) { return std::isfinite(w); });
  s.rejected = Rejected();
  return s;
}

LearnerResult LearnerLoop::Finish() {
  if (log_->files()) {
    if (!Checkpoint() && result_.ok) {
      result_.ok = false;
      result_.error = "the last checkpoint could not be written";
    }
    log_->DrawCurves();
  }
  result_.rejected = Rejected();
  std::string reasons;
  for (const auto& [why, n] : result_.rejected) reasons += fmt::format(" {}={}", why, n);
  spdlog::info(
      "{} steps, {} updates, {} episodes in {:.0f}s; checkpoint {}; fragments from {} "
      "actors; rejected: {}{}",
      steps_, trainer_.updates(), episodes_, Elapsed(), result_.checkpoint, incarnations_.size(),
      intake_.rejected_total(), reasons);
  result_.steps = steps_;
  result_.updates = trainer_.updates();
  result_.episodes = episodes_;
  result_.incarnations = static_cast<int>(incarnations_.size());
  result_.weights = trainer_.Weights();
  return result_;
}

}  // namespace

LearnerResult RunLearner(const TrainConfig& config, const Scenario& scenario, Trainer* trainer,
                         LearnerChannel* channel, const LearnerOptions& options) {
  return LearnerLoop(config, scenario, trainer, channel, options).Run();
}

}  // namespace swarm
