// The two channel ends (common/channel.h) over Cyclone DDS. Topics and QoS as
// DESIGN.md lays them out; everything of one run lives in the DDS partition "swarm.<run id>",
// so runs on one domain never see each other.
//
// Trajectory samples stay at most `max_sample_bytes` (256 KiB): the actor side cuts a
// fragment into parts by ranges of agents, each a complete fragment for its agents (GAE runs
// per agent, so nothing is lost by the cut); the episode returns travel with part 0.
#pragma once

#include <array>
#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "common/channel.h"
#include "common/dds/dds.h"
#include "common/log.h"

struct swarm_wire_RunSpec;  // idl/swarm.h

namespace swarm {

std::string PartitionOf(const std::string& run_id);

// The payload bytes of a fragment on the wire.
size_t WireBytes(const Fragment& f);

// Cuts `f` into parts of whole agents whose payload stays within max_bytes (at least one agent
// each); `state_floats` is a recurrent policy's state per agent (0: none). One part (f
// itself, part 0 of 1) when it fits.
std::vector<Fragment> SplitFragment(const Fragment& f, size_t max_bytes, size_t state_floats);

constexpr size_t kMaxSampleBytes = 256 * 1024;

class DdsLearnerChannel : public LearnerChannel {
 public:
  // Publishes `spec` (transient-local) at once.
  explicit DdsLearnerChannel(const RunSpec& spec, dds_domainid_t domain = 0);
  ~DdsLearnerChannel() override;

  // The next trajectory part of this run. Parts with another run id are dropped, counted
  // ("run-id") and warned of (rate-limited); a sample that does not deserialise never gets
  // here (Cyclone drops it).
  bool Take(Fragment* fragment, std::chrono::milliseconds timeout) override;
  void PublishPolicy(std::shared_ptr<const PolicySnapshot> policy) override;
  void Close() override;
  // Actors with a heartbeat in the last `kActorTimeout`.
  std::vector<ActorStatus> Actors() override;
  std::map<std::string, int64_t> Rejected() override;
  bool loopback_default() const { return participant_.loopback_default(); }
  const std::string& security() const { return participant_.security(); }

  // Trajectory samples the learner queues for `spec`: one buffer's worth of parts. More
  // only ages (a part that waits longer than max_policy_lag updates is dropped at intake),
  // while a full queue makes the actors wait (backpressure) and leaves the cores to the
  // learner. The rest of the queue is in the actors' writers, bounded by the configuration's
  // WhcHigh (dds.cpp) and kWriterDepth (docs/benchmarks.md, "Policy lag").
  static int ReaderDepth(const RunSpec& spec);

 private:
  RunSpec spec_;
  dds::Participant participant_;
  dds::Endpoint spec_writer_, weights_writer_, trajectory_reader_, status_reader_;
  dds::DataWait trajectory_wait_;
  std::atomic<bool> closed_{false};
  std::mutex mu_;
  std::map<uint64_t, ActorStatus> actors_;
  std::map<std::string, int64_t> rejected_;
  log::RateLimited foreign_;  // warnings of parts from another run
  void* take_buf_;            // a swarm_wire_Trajectory that every Take deserialises into
};

// Deletes `channel` on a thread of its own and waits at most `limit`. Cyclone can block
// deleting a reader that a receive thread is still filling (the destructor works round the
// usual case); false when the deletion did not finish in time, and the caller should exit
// without it (the actors see the learner's lease end).
bool CloseWithin(std::unique_ptr<DdsLearnerChannel> channel, std::chrono::milliseconds limit);

// The actor's end. It acts only on weights it can trust as far as DDS without security lets
// it tell: from the participant that published the RunSpec it accepted (the learner), of
// the run's sizes, finite and within SnapshotRefusal's bounds, and with a version above the
// last one that learner sent. A RunSpec from another participant waits while the learner's
// RunSpec writer is matched (alive), and is taken for a restarted learner once it is gone
// (closed, or its lease ended: 10 s after a kill). Everything refused is counted by reason
// (Refused) and warned of, rate-limited.
class DdsActorChannel : public ActorChannel {
 public:
  // Throws (any std::exception) when a RunSpec is not one to act on; its message is logged.
  using SpecCheck = std::function<void(const RunSpec&)>;
  // `check` (may be empty) runs on every RunSpec before it is accepted.
  DdsActorChannel(const std::string& run_id, uint64_t incarnation, dds_domainid_t domain = 0,
                  SpecCheck check = {});
  ~DdsActorChannel() override;

  // Waits for the run's RunSpec: false when `stop` is set or the channel is closed first.
  bool WaitRunSpec(RunSpec* spec, const std::atomic<bool>& stop) override;
  // Publishes the fragment in parts; waits while no learner is there (and retries while the
  // learner's queue is full). False once closed.
  bool Publish(Fragment fragment) override { return Write(fragment); }
  // The same without taking the fragment (nothing is copied when it fits one sample).
  bool Write(const Fragment& fragment);
  std::shared_ptr<const PolicySnapshot> LatestPolicy() override;
  // Waits for a policy of at least `version`, or any new policy from a restarted learner
  // (its versions may start lower, or where the last one stopped), at most `timeout`; null
  // once closed.
  using ActorChannel::WaitPolicy;
  std::shared_ptr<const PolicySnapshot> WaitPolicy(int64_t version,
                                                   std::chrono::milliseconds timeout) override;
  void Close() override;
  void Heartbeat(const ActorStatus& status) override;
  // Whether a learner's trajectory reader is matched now.
  bool LearnerPresent() override;
  // Weights and RunSpecs refused, by reason: "run-id", "not-learner", "weights-size",
  // "normaliser-size", "non-finite", "absurd", "version-back", "foreign-runspec",
  // "runspec-mismatch", "runspec-unreadable", "runspec-invalid", "writer-gone".
  std::map<std::string, int64_t> Refused() override;
  static constexpr int kWriterDepth = 1;  // trajectory samples per actor not yet acknowledged
  // RunSpec and weights samples the readers keep until taken: another writer's burst does not
  // push out the learner's latest before the actor sees it.
  static constexpr int kWeightsDepth = 8;

  using Guid = std::array<uint8_t, 16>;  // a DDS participant

 private:
  // Waits while no learner is there; false once closed.
  bool WaitForLearner();
  // Takes any new RunSpec and weights samples; true when new weights were accepted. Holds mu_.
  bool PollLocked();
  void PollSpecsLocked();
  // A RunSpec of another participant, waiting for the learner to go.
  struct PendingSpec {
    RunSpec spec;
    Guid from;
    uint64_t writer;      // its RunSpec writer's handle
    int64_t num_weights;  // GaussianPolicy::CountWeights(spec)
    int64_t arrival;      // order of arrival
  };
  struct PendingWeights {
    std::shared_ptr<PolicySnapshot> policy;
    int64_t arrival;
  };
  // Makes `p` the learner's RunSpec; the waiting weights of its participant are its first.
  void AdoptLocked(PendingSpec p);
  bool CompatibleLocked(const RunSpec& s) const;
  // One RunSpec sample: ignored (the learner's), refused, or waiting in pending_specs_.
  void TakeSpecLocked(const swarm_wire_RunSpec& w, const dds_sample_info_t& info);
  // Accepts checked weights from the learner unless their version goes back; true when
  // accepted.
  bool OfferLocked(std::shared_ptr<PolicySnapshot> p);
  bool LearnerAliveLocked();
  void RefuseLocked(const char* why, const std::string& what);
  // The participant of the writer `handle` that `reader` matches, none when it is gone.
  static std::optional<Guid> MatchedWriter(dds_entity_t reader, uint64_t handle);

  std::string run_id_;
  uint64_t incarnation_;
  SpecCheck check_;
  dds::Participant participant_;
  dds::Endpoint spec_reader_, weights_reader_, trajectory_writer_, status_writer_;
  dds::DataWait spec_wait_, weights_wait_;
  std::atomic<bool> closed_{false};
  std::mutex mu_;
  std::shared_ptr<const PolicySnapshot> policy_;
  // The policy is a new learner's first, perhaps not newer than the last one's. Cleared
  // when a caller gets it.
  bool restarted_ = false;
  bool first_weights_ = false;  // none yet from the accepted learner
  uint64_t sequence_ = 0;
  size_t state_floats_ = 0;  // recurrent state per agent, from the RunSpec
  // The accepted learner: its RunSpec, weight count, participant and RunSpec writer.
  bool joined_ = false;
  RunSpec spec_;
  int64_t num_weights_ = 0;
  Guid learner_{};
  uint64_t learner_writer_ = 0;
  // RunSpecs of other participants (the newest of each), and the latest weights of other
  // participants, for a restarted learner whose weights arrive before its RunSpec or wait
  // for the old learner to go: kPending each at most, the oldest dropped first.
  static constexpr size_t kPending = 4;
  std::map<Guid, PendingSpec> pending_specs_;
  std::map<Guid, PendingWeights> pending_weights_;
  int64_t arrivals_ = 0;
  std::map<std::string, int64_t> refused_;
  std::map<std::string, log::RateLimited> refusals_;  // warnings, per reason
};

}  // namespace swarm
