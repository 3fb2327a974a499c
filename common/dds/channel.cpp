#include "common/dds/channel.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <span>
#include <thread>

#include "common/policy.h"
#include "idl/swarm.h"

namespace swarm {
namespace {

using Clock = std::chrono::steady_clock;

// A wire sequence that points at `v` (no copy; Cyclone does not free it).
template <typename Seq, typename T>
void Alias(Seq* s, const std::vector<T>& v) {
  s->_maximum = s->_length = static_cast<uint32_t>(v.size());
  s->_buffer = const_cast<T*>(v.data());
  s->_release = false;
}

template <typename Seq>
auto Copy(const Seq& s) {
  using T = std::remove_pointer_t<decltype(s._buffer)>;
  return std::vector<T>(s._buffer, s._buffer + s._length);
}

// Copies into `v`, keeping its memory when it is big enough.
template <typename Seq, typename T>
void CopyInto(const Seq& s, std::vector<T>* v) {
  v->assign(s._buffer, s._buffer + s._length);
}

std::vector<uint8_t> Bytes(const std::string& s) { return {s.begin(), s.end()}; }

// The heartbeat's fields, between ActorStatus and the wire's ActorStatus.
template <typename From, typename To>
void CopyStatus(const From& from, To* to) {
  to->policy_version = from.policy_version;
  to->steps = from.steps;
  to->steps_per_second = from.steps_per_second;
  to->fragments = from.fragments;
  to->envs = from.envs;
  to->agents = from.agents;
}

void FromWire(const swarm_wire_Trajectory& t, Fragment* f) {
  f->actor = t.actor;
  f->sequence = t.sequence_number;
  f->policy_version = t.policy_version;
  f->steps = static_cast<int>(t.steps);
  f->agents = static_cast<int>(t.agents);
  f->obs_size = static_cast<int>(t.obs_size);
  f->act_size = static_cast<int>(t.act_size);
  CopyInto(t.obs, &f->obs);
  CopyInto(t.actions, &f->actions);
  CopyInto(t.logp, &f->logp);
  CopyInto(t.rewards, &f->rewards);
  CopyInto(t.dones, &f->dones);
  CopyInto(t.final_obs, &f->final_obs);
  CopyInto(t.episode_returns, &f->episode_returns);
  CopyInto(t.initial_state, &f->initial_state);
  f->part = t.part;
  f->parts = t.parts;
}

// Takes one sample from `reader` into `out` via a loan; returns false when there is none.
// `use` sees the sample only when it carries data.
template <typename T, typename Use>
bool TakeOne(dds_entity_t reader, const char* what, Use use) {
  void* buf[1] = {nullptr};
  dds_sample_info_t info[1];
  const dds_return_t n = dds::Check(dds_take(reader, buf, info, 1, 1), what);
  if (n <= 0) return false;
  if (info[0].valid_data) {
    if constexpr (std::is_invocable_v<Use, const T&, const dds_sample_info_t&>)
      use(*static_cast<const T*>(buf[0]), info[0]);
    else
      use(*static_cast<const T*>(buf[0]));
  }
  dds::Check(dds_return_loan(reader, buf, n), what);
  return true;
}

}  // namespace

std::string PartitionOf(const std::string& run_id) { return "swarm." + run_id; }

size_t WireBytes(const Fragment& f) {
  return sizeof(float) * (f.obs.size() + f.actions.size() + f.logp.size() + f.rewards.size() +
                          f.final_obs.size() + f.episode_returns.size() + f.initial_state.size()) +
         f.dones.size();
}

std::vector<Fragment> SplitFragment(const Fragment& f, size_t max_bytes, size_t state_floats) {
  const size_t steps = f.steps, n = f.agents, obs = f.obs_size, act = f.act_size;
  const size_t seqs = state_floats > 0 && n > 0 ? f.initial_state.size() / (n * state_floats) : 0;
  const size_t per_agent =
      sizeof(float) * ((steps + 1) * obs + steps * (act + 2) + seqs * state_floats) + steps +
      sizeof(float) * f.final_obs.size() / std::max<size_t>(1, n);
  const size_t group = std::max<size_t>(1, max_bytes / std::max<size_t>(1, per_agent));
  if (group >= n) {
    std::vector<Fragment> one(1, f);
    one[0].part = 0, one[0].parts = 1;
    return one;
  }
  const size_t parts = (n + group - 1) / group;
  // Done entries in (t, a) order own the final_obs rows in that order.
  std::vector<size_t> final_row(steps * n, 0);
  for (size_t i = 0, k = 0; i < steps * n; ++i)
    if (f.dones[i]) final_row[i] = k++;
  std::vector<Fragment> out(parts);
  for (size_t p = 0; p < parts; ++p) {
    const size_t a0 = p * group, a1 = std::min(n, a0 + group);
    Fragment& g = out[p];
    g.actor = f.actor;
    g.sequence = f.sequence;
    g.policy_version = f.policy_version;
    g.steps = f.steps;
    g.agents = static_cast<int>(a1 - a0);
    g.obs_size = f.obs_size;
    g.act_size = f.act_size;
    g.part = static_cast<uint32_t>(p);
    g.parts = static_cast<uint32_t>(parts);
    auto rows = [&](const auto& from, auto* to, size_t row0, size_t row1, size_t width) {
      to->insert(to->end(), from.begin() + row0 * width, from.begin() + row1 * width);
    };
    for (size_t t = 0; t <= steps; ++t) rows(f.obs, &g.obs, t * n + a0, t * n + a1, obs);
    for (size_t t = 0; t < steps; ++t) {
      const size_t r0 = t * n + a0, r1 = t * n + a1;
      rows(f.actions, &g.actions, r0, r1, act);
      rows(f.logp, &g.logp, r0, r1, 1);
      rows(f.rewards, &g.rewards, r0, r1, 1);
      rows(f.dones, &g.dones, r0, r1, 1);
      for (size_t i = r0; i < r1; ++i)
        if (f.dones[i]) rows(f.final_obs, &g.final_obs, final_row[i], final_row[i] + 1, obs);
    }
    // initial_state: sequence c, agent a at row c * n + a of state_floats.
    for (size_t c = 0; c < seqs; ++c)
      rows(f.initial_state, &g.initial_state, c * n + a0, c * n + a1, state_floats);
    if (p == 0) g.episode_returns = f.episode_returns;
  }
  return out;
}

int DdsLearnerChannel::ReaderDepth(const RunSpec& spec) {
  // An agent-step is its observation, action, log-probability, reward and done flag.
  const size_t step_bytes = sizeof(float) * (spec.obs_size + spec.act_size + 2) + 1,
               buffer_bytes = step_bytes * std::max<int64_t>(1, spec.config.buffer_size());
  // A buffer arrives in fragments cut into parts of whole agents: one part more per fragment
  // at most for the cuts.
  const size_t parts = buffer_bytes / kMaxSampleBytes + 2;
  return static_cast<int>(std::clamp<size_t>(parts, 4, 256));
}

DdsLearnerChannel::DdsLearnerChannel(const RunSpec& spec, dds_domainid_t domain)
    : spec_(spec),
      participant_(domain),
      spec_writer_(dds::MakeWriter(participant_, &swarm_wire_RunSpec_desc, "swarm_RunSpec",
                                   PartitionOf(spec.run_id), dds::TopicQos::kLatest)),
      weights_writer_(dds::MakeWriter(participant_, &swarm_wire_PolicyWeights_desc,
                                      "swarm_PolicyWeights", PartitionOf(spec.run_id),
                                      dds::TopicQos::kLatest)),
      trajectory_reader_(dds::MakeReader(participant_, &swarm_wire_Trajectory_desc,
                                         "swarm_Trajectory", PartitionOf(spec.run_id),
                                         dds::TopicQos::kStream, ReaderDepth(spec))),
      status_reader_(dds::MakeReader(participant_, &swarm_wire_ActorStatus_desc,
                                     "swarm_ActorStatus", PartitionOf(spec.run_id),
                                     dds::TopicQos::kHeartbeat)),
      trajectory_wait_(participant_, trajectory_reader_.entity.get()),
      take_buf_(dds_alloc(sizeof(swarm_wire_Trajectory))) {
  if (take_buf_ == nullptr) throw dds::DdsError("out of memory for a trajectory sample");
  std::memset(take_buf_, 0, sizeof(swarm_wire_Trajectory));
  const std::vector<uint8_t> scenario = Bytes(spec.scenario.SerializeAsString()),
                             config = Bytes(spec.config.SerializeAsString());
  swarm_wire_RunSpec w{};
  w.run_id = const_cast<char*>(spec_.run_id.c_str());
  w.learner = spec.learner;
  w.obs_size = static_cast<uint32_t>(spec.obs_size);
  w.act_size = static_cast<uint32_t>(spec.act_size);
  Alias(&w.scenario, scenario);
  Alias(&w.config, config);
  dds::Check(dds_write(spec_writer_.entity.get(), &w), "dds_write RunSpec");
}

DdsLearnerChannel::~DdsLearnerChannel() {
  Close();
  // While the trajectory reader is full, Cyclone's receive thread waits for room, and
  // deleting the reader waits for that thread: a hang if the actors keep writing. (Moving the
  // subscriber to another partition would unmatch them, but Cyclone 0.10 does not support
  // changing a partition; deleting the RunSpec writer first, so that actors stop writing,
  // made the hang certain instead of rare.) So take what arrives until nothing has come for
  // 300 ms, 3 s at most, then delete the reader. With 8 busy actors the deletion can still
  // hang; swarm_learner gives it 5 s and then exits without it.
  const dds_entity_t reader = trajectory_reader_.entity.get();
  const auto give_up = Clock::now() + std::chrono::seconds(3);
  for (int quiet = 0; quiet < 60 && Clock::now() < give_up;) {
    void* buf[16] = {nullptr};
    dds_sample_info_t info[16];
    const dds_return_t n = dds_take(reader, buf, info, 16, 16);
    if (n < 0) break;
    if (n > 0) {
      if (dds_return_loan(reader, buf, n) < 0) break;
      quiet = 0;
    } else {
      ++quiet;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  // Every Take deserialised into this one sample: free what its sequences hold, then it.
  dds_sample_free(take_buf_, &swarm_wire_Trajectory_desc, DDS_FREE_ALL);
}

bool CloseWithin(std::unique_ptr<DdsLearnerChannel> channel, std::chrono::milliseconds limit) {
  auto closed = std::make_shared<std::atomic<bool>>(false);
  // Detached when it hangs: the process is about to exit, and the thread owns the channel.
  std::thread closer([c = std::move(channel), closed]() mutable {
    c.reset();
    *closed = true;
  });
  const auto give_up = Clock::now() + limit;
  while (!*closed && Clock::now() < give_up)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (!*closed) {
    closer.detach();
    return false;
  }
  closer.join();
  return true;
}

bool DdsLearnerChannel::Take(Fragment* f, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!closed_) {
    bool got = false;
    // Into the same sample every time: Cyclone reuses its sequences' memory.
    void* buf[1] = {take_buf_};
    dds_sample_info_t info[1];
    const dds_return_t n = dds::Check(dds_take(trajectory_reader_.entity.get(), buf, info, 1, 1),
                                      "dds_take Trajectory");
    const bool any = n > 0;
    if (any && info[0].valid_data) {
      const auto& t = *static_cast<const swarm_wire_Trajectory*>(take_buf_);
      if (t.run_id == nullptr || spec_.run_id != t.run_id) {
        std::lock_guard lock(mu_);
        ++rejected_["run-id"];
        int64_t repeats = 0;
        if (foreign_.Due(&repeats))
          spdlog::warn(
              "dropped a trajectory part of run '{}' from actor {:016x}: this is run "
              "'{}' (run-id; {} more since the last warning)",
              t.run_id ? t.run_id : "", t.actor, spec_.run_id, repeats);
      } else {
        FromWire(t, f);
        got = true;
      }
    }
    if (got) return true;
    if (any) continue;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) return false;
    trajectory_wait_.Wait(std::min(left, std::chrono::milliseconds(100)));
  }
  return false;
}

void DdsLearnerChannel::PublishPolicy(std::shared_ptr<const PolicySnapshot> policy) {
  swarm_wire_PolicyWeights w{};
  w.run_id = const_cast<char*>(spec_.run_id.c_str());
  w.version = policy->version;
  w.fragment_samples =
      static_cast<uint32_t>(std::clamp<int64_t>(policy->fragment_samples, 0, 1 << 30));
  w.progress = policy->progress;
  Alias(&w.weights, policy->weights);
  Alias(&w.obs_mean, policy->obs_mean);
  Alias(&w.obs_inv_std, policy->obs_inv_std);
  dds::Check(dds_write(weights_writer_.entity.get(), &w), "dds_write PolicyWeights");
}

void DdsLearnerChannel::Close() {
  if (!closed_.exchange(true)) trajectory_wait_.Trigger();
}

std::vector<ActorStatus> DdsLearnerChannel::Actors() {
  const auto now = Clock::now();
  std::lock_guard lock(mu_);
  auto seen = [&](const swarm_wire_ActorStatus& s) {
    if (s.run_id == nullptr || spec_.run_id != s.run_id) return;
    ActorStatus& a = actors_[s.actor];
    a.actor = s.actor;
    CopyStatus(s, &a);
    a.last_seen = now;
  };
  while (
      TakeOne<swarm_wire_ActorStatus>(status_reader_.entity.get(), "dds_take ActorStatus", seen)) {
  }
  return LiveActors(&actors_, now);
}

std::map<std::string, int64_t> DdsLearnerChannel::Rejected() {
  std::lock_guard lock(mu_);
  return rejected_;
}

DdsActorChannel::DdsActorChannel(const std::string& run_id, uint64_t incarnation,
                                 dds_domainid_t domain, SpecCheck check)
    : run_id_(run_id),
      incarnation_(incarnation),
      check_(std::move(check)),
      participant_(domain),
      spec_reader_(dds::MakeReader(participant_, &swarm_wire_RunSpec_desc, "swarm_RunSpec",
                                   PartitionOf(run_id), dds::TopicQos::kLatest, kWeightsDepth)),
      weights_reader_(dds::MakeReader(participant_, &swarm_wire_PolicyWeights_desc,
                                      "swarm_PolicyWeights", PartitionOf(run_id),
                                      dds::TopicQos::kLatest, kWeightsDepth)),
      trajectory_writer_(dds::MakeWriter(participant_, &swarm_wire_Trajectory_desc,
                                         "swarm_Trajectory", PartitionOf(run_id),
                                         dds::TopicQos::kStream, kWriterDepth)),
      status_writer_(dds::MakeWriter(participant_, &swarm_wire_ActorStatus_desc,
                                     "swarm_ActorStatus", PartitionOf(run_id),
                                     dds::TopicQos::kHeartbeat)),
      spec_wait_(participant_, spec_reader_.entity.get()),
      weights_wait_(participant_, weights_reader_.entity.get()) {}

DdsActorChannel::~DdsActorChannel() { Close(); }

namespace {

// A RunSpec from the wire (sizes clamped to 2^20), or nothing when its protobufs do not parse.
std::optional<RunSpec> FromWire(const swarm_wire_RunSpec& w) {
  RunSpec s;
  s.run_id = w.run_id;
  s.learner = w.learner;
  s.obs_size = static_cast<int>(std::min<uint32_t>(w.obs_size, 1 << 20));
  s.act_size = static_cast<int>(std::min<uint32_t>(w.act_size, 1 << 20));
  if (!s.scenario.ParseFromArray(w.scenario._buffer, static_cast<int>(w.scenario._length)) ||
      !s.config.ParseFromArray(w.config._buffer, static_cast<int>(w.config._length)))
    return std::nullopt;
  return s;
}

std::shared_ptr<PolicySnapshot> FromWire(const swarm_wire_PolicyWeights& w) {
  auto p = std::make_shared<PolicySnapshot>();
  p->version = w.version;
  p->fragment_samples = w.fragment_samples;
  // NaN or out of range: 0-1.
  p->progress = std::isfinite(w.progress) ? std::clamp(w.progress, 0.0f, 1.0f) : 0.0f;
  p->weights = Copy(w.weights);
  p->obs_mean = Copy(w.obs_mean);
  p->obs_inv_std = Copy(w.obs_inv_std);
  return p;
}

std::string Hex(const DdsActorChannel::Guid& g) {
  std::string s;
  for (uint8_t b : g) s += fmt::format("{:02x}", b);
  return s;
}

}  // namespace

std::optional<DdsActorChannel::Guid> DdsActorChannel::MatchedWriter(dds_entity_t reader,
                                                                    uint64_t handle) {
  dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader, handle);
  if (e == nullptr) return std::nullopt;
  Guid g;
  std::memcpy(g.data(), e->participant_key.v, g.size());
  dds_builtintopic_free_endpoint(e);
  return g;
}

bool DdsActorChannel::LearnerAliveLocked() {
  return MatchedWriter(spec_reader_.entity.get(), learner_writer_).has_value();
}

void DdsActorChannel::RefuseLocked(const char* why, const std::string& what) {
  ++refused_[why];
  int64_t repeats = 0;
  if (refusals_[why].Due(&repeats))
    spdlog::warn("refused {}: {} ({} more since the last warning of this reason)", what, why,
                 repeats);
}

// Whether a new learner's RunSpec could drive this actor: the worlds and the policy it has.
bool DdsActorChannel::CompatibleLocked(const RunSpec& s) const {
  return s.obs_size == spec_.obs_size && s.act_size == spec_.act_size &&
         s.config.algorithm() == spec_.config.algorithm() &&
         s.config.network().SerializeAsString() == spec_.config.network().SerializeAsString() &&
         s.scenario.SerializeAsString() == spec_.scenario.SerializeAsString();
}

void DdsActorChannel::AdoptLocked(PendingSpec p) {
  if (joined_)
    spdlog::info("learner {:016x} is gone; following learner {:016x}", spec_.learner,
                 p.spec.learner);
  num_weights_ = p.num_weights;
  state_floats_ = 2 * static_cast<size_t>(p.spec.config.network().lstm_size());
  spec_ = std::move(p.spec);
  learner_ = p.from;
  learner_writer_ = p.writer;
  first_weights_ = true;  // taken whatever their version
  joined_ = true;
  pending_specs_.clear();
  auto it = pending_weights_.find(p.from);
  if (it != pending_weights_.end() &&
      SnapshotRefusal(*it->second.policy, num_weights_, spec_.obs_size, LogStdWeights(spec_)) ==
          nullptr)
    OfferLocked(std::move(it->second.policy));
  pending_weights_.clear();
}

void DdsActorChannel::TakeSpecLocked(const swarm_wire_RunSpec& w, const dds_sample_info_t& info) {
  if (w.run_id == nullptr || run_id_ != w.run_id) {
    RefuseLocked("run-id", "a RunSpec of another run");
    return;
  }
  const dds_entity_t reader = spec_reader_.entity.get();
  const std::optional<Guid> from = MatchedWriter(reader, info.publication_handle);
  if (!from) {
    RefuseLocked("writer-gone", "a RunSpec whose writer has gone");
    return;
  }
  if (joined_ && *from == learner_) {  // the learner's again (perhaps rediscovered)
    learner_writer_ = info.publication_handle;
    return;
  }
  std::optional<RunSpec> s = FromWire(w);
  if (!s) {
    RefuseLocked("runspec-unreadable", "a RunSpec");
    return;
  }
  const std::string what =
      fmt::format("the RunSpec of learner {:016x} from participant {}", s->learner, Hex(*from));
  int64_t num_weights = 0;
  try {
    if (check_) check_(*s);
    num_weights = GaussianPolicy::CountWeights(*s);
  } catch (const std::exception& e) {
    RefuseLocked("runspec-invalid", fmt::format("{} ({})", what, e.what()));
    return;
  }
  if (joined_ && !CompatibleLocked(*s)) {
    RefuseLocked("runspec-mismatch",
                 what + ", whose scenario, network or sizes are not this actor's");
    return;
  }
  if (joined_ && LearnerAliveLocked())
    RefuseLocked("foreign-runspec",
                 fmt::format("{} while learner {:016x} is alive", what, spec_.learner));
  // It waits (counted once) until the learner goes: the newest of each participant, and at
  // most kPending participants, those whose writer has gone dropped first, then the oldest.
  if (pending_specs_.size() >= kPending && !pending_specs_.contains(*from)) {
    auto drop = pending_specs_.begin();
    for (auto it = pending_specs_.begin(); it != pending_specs_.end(); ++it) {
      const bool gone = !MatchedWriter(reader, it->second.writer);
      if (gone || it->second.arrival < drop->second.arrival) drop = it;
      if (gone) break;
    }
    pending_specs_.erase(drop);
  }
  pending_specs_[*from] =
      PendingSpec{std::move(*s), *from, info.publication_handle, num_weights, ++arrivals_};
}

void DdsActorChannel::PollSpecsLocked() {
  const dds_entity_t reader = spec_reader_.entity.get();
  for (int i = 0; i < kWeightsDepth; ++i)  // what the reader holds, then the next poll
    if (!TakeOne<swarm_wire_RunSpec>(
            reader, "dds_take RunSpec",
            [&](const swarm_wire_RunSpec& w, const dds_sample_info_t& info) {
              TakeSpecLocked(w, info);
            }))
      break;
  if (pending_specs_.empty() || (joined_ && LearnerAliveLocked())) return;
  // The newest RunSpec whose writer is still there: a restarted learner's, not one that came
  // and went.
  const PendingSpec* best = nullptr;
  for (const auto& [from, p] : pending_specs_)
    if ((best == nullptr || p.arrival > best->arrival) && MatchedWriter(reader, p.writer))
      best = &p;
  if (best == nullptr) {
    pending_specs_.clear();
    return;
  }
  PendingSpec chosen = *best;
  AdoptLocked(std::move(chosen));
}

bool DdsActorChannel::OfferLocked(std::shared_ptr<PolicySnapshot> p) {
  if (policy_ && !first_weights_ && p->version <= policy_->version) {
    RefuseLocked("version-back", fmt::format("weights v{} after v{} from the same learner",
                                             p->version, policy_->version));
    return false;
  }
  if (first_weights_ && policy_) restarted_ = true;  // a new learner's, whatever the version
  first_weights_ = false;
  policy_ = std::move(p);
  return true;
}

bool DdsActorChannel::WaitRunSpec(RunSpec* spec, const std::atomic<bool>& stop) {
  while (!closed_ && !stop) {
    {
      std::lock_guard lock(mu_);
      PollSpecsLocked();
      if (joined_) {
        *spec = spec_;
        return true;
      }
    }
    spec_wait_.Wait(std::chrono::milliseconds(200));
  }
  return false;
}

bool DdsActorChannel::PollLocked() {
  PollSpecsLocked();
  if (!joined_) return false;  // weights wait in the reader until there is a RunSpec
  bool any = false;
  const dds_entity_t reader = weights_reader_.entity.get();
  while (TakeOne<swarm_wire_PolicyWeights>(
      reader, "dds_take PolicyWeights",
      [&](const swarm_wire_PolicyWeights& w, const dds_sample_info_t& info) {
        if (w.run_id == nullptr || run_id_ != w.run_id) {
          RefuseLocked("run-id", "weights of another run");
          return;
        }
        auto p = FromWire(w);
        const std::string what = fmt::format("weights v{}", p->version);
        if (const char* why =
                SnapshotRefusal(*p, num_weights_, spec_.obs_size, LogStdWeights(spec_))) {
          RefuseLocked(why, what);
          return;
        }
        const std::optional<Guid> from = MatchedWriter(reader, info.publication_handle);
        if (!from) {  // e.g. a learner's last weights, taken after it exited
          RefuseLocked("writer-gone", what + " whose writer has gone");
          return;
        }
        if (*from == learner_) {
          any |= OfferLocked(std::move(p));
          return;
        }
        // Not the learner's: counted, and kept in case it is a restarted learner's whose
        // RunSpec has not come yet or waits for the old learner to go.
        RefuseLocked("not-learner",
                     fmt::format("{} from participant {}, not the learner", what, Hex(*from)));
        if (pending_weights_.size() >= kPending && !pending_weights_.contains(*from)) {
          auto oldest = pending_weights_.begin();
          for (auto it = pending_weights_.begin(); it != pending_weights_.end(); ++it)
            if (it->second.arrival < oldest->second.arrival) oldest = it;
          pending_weights_.erase(oldest);
        }
        pending_weights_[*from] = PendingWeights{std::move(p), ++arrivals_};
      })) {
  }
  return any;
}

std::shared_ptr<const PolicySnapshot> DdsActorChannel::LatestPolicy() {
  std::lock_guard lock(mu_);
  PollLocked();
  restarted_ = false;
  return policy_;
}

std::shared_ptr<const PolicySnapshot> DdsActorChannel::WaitPolicy(
    int64_t version, std::chrono::milliseconds timeout) {
  const auto start = Clock::now();
  while (!closed_) {
    {
      std::lock_guard lock(mu_);
      PollLocked();
      if (policy_ && (policy_->version >= version || restarted_)) {
        restarted_ = false;
        return policy_;
      }
    }
    auto wait = std::chrono::milliseconds(200);
    if (timeout != kWaitForever) {
      const auto left =
          timeout - std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - start);
      if (left <= std::chrono::milliseconds(0)) {
        std::lock_guard lock(mu_);
        return policy_;
      }
      wait = std::min(wait, left);
    }
    bool joined;
    {
      std::lock_guard lock(mu_);
      joined = joined_;
    }
    // Before a RunSpec, weights stay in their reader (whose wait would not block).
    (joined ? weights_wait_ : spec_wait_).Wait(wait);
  }
  return nullptr;
}

std::map<std::string, int64_t> DdsActorChannel::Refused() {
  std::lock_guard lock(mu_);
  return refused_;
}

bool DdsActorChannel::LearnerPresent() {
  return dds::MatchedReaders(trajectory_writer_.entity.get()) > 0;
}

bool DdsActorChannel::WaitForLearner() {
  while (!closed_ && !LearnerPresent()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return !closed_;
}

bool DdsActorChannel::Write(const Fragment& fragment) {
  // A fragment that fits one sample goes as it is (no copy); a bigger one in parts.
  std::vector<Fragment> parts;
  if (fragment.agents > 1 && WireBytes(fragment) > kMaxSampleBytes)
    parts = SplitFragment(fragment, kMaxSampleBytes, state_floats_);
  for (const Fragment& part :
       parts.empty() ? std::span<const Fragment>(&fragment, 1) : std::span<const Fragment>(parts)) {
    if (!WaitForLearner()) return false;  // rather than write into nothing
    swarm_wire_Trajectory w{};
    w.actor = incarnation_;
    w.run_id = const_cast<char*>(run_id_.c_str());
    w.sequence_number = sequence_++;
    w.policy_version = part.policy_version;
    w.steps = static_cast<uint32_t>(part.steps);
    w.agents = static_cast<uint32_t>(part.agents);
    w.obs_size = static_cast<uint32_t>(part.obs_size);
    w.act_size = static_cast<uint32_t>(part.act_size);
    w.part = part.part;
    w.parts = part.parts;
    Alias(&w.obs, part.obs);
    Alias(&w.actions, part.actions);
    Alias(&w.logp, part.logp);
    Alias(&w.rewards, part.rewards);
    Alias(&w.dones, part.dones);
    Alias(&w.final_obs, part.final_obs);
    Alias(&w.episode_returns, part.episode_returns);
    Alias(&w.initial_state, part.initial_state);
    // A full learner queue makes the write time out: backpressure; try again.
    for (;;) {
      const dds_return_t rc = dds_write(trajectory_writer_.entity.get(), &w);
      if (rc == DDS_RETCODE_OK) break;
      if (rc != DDS_RETCODE_TIMEOUT) dds::Check(rc, "dds_write Trajectory");
      if (!WaitForLearner()) return false;  // it may have left: wait for one again
    }
  }
  return true;
}

void DdsActorChannel::Heartbeat(const ActorStatus& a) {
  swarm_wire_ActorStatus s{};
  s.actor = incarnation_;
  s.run_id = const_cast<char*>(run_id_.c_str());
  CopyStatus(a, &s);
  dds::Check(dds_write(status_writer_.entity.get(), &s), "dds_write ActorStatus");
}

void DdsActorChannel::Close() {
  if (!closed_.exchange(true)) {
    spec_wait_.Trigger();
    weights_wait_.Trigger();
  }
}

}  // namespace swarm
