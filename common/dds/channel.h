// The two channel ends (common/channel.h) over Cyclone DDS. Topics and QoS as
// DESIGN.md lays them out; everything of one run lives in the DDS partition "swarm.<run id>",
// so runs on one domain never see each other.
//
// Trajectory samples stay at most `max_sample_bytes` (256 KiB): the actor side cuts a
// fragment into parts by ranges of agents, each a complete fragment for its agents (GAE runs
// per agent, so nothing is lost by the cut); the episode returns travel with part 0.
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/channel.h"
#include "common/dds/dds.h"
#include "common/log.h"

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

class DdsActorChannel : public ActorChannel {
 public:
  DdsActorChannel(const std::string& run_id, uint64_t incarnation, dds_domainid_t domain = 0);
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
  static constexpr int kWriterDepth = 1;  // trajectory samples per actor not yet acknowledged

 private:
  // Waits while no learner is there; false once closed.
  bool WaitForLearner();
  // Takes any new weights sample; true when one was taken.
  bool PollWeights();

  std::string run_id_;
  uint64_t incarnation_;
  dds::Participant participant_;
  dds::Endpoint spec_reader_, weights_reader_, trajectory_writer_, status_writer_;
  dds::DataWait spec_wait_, weights_wait_;
  std::atomic<bool> closed_{false};
  std::mutex mu_;
  std::shared_ptr<const PolicySnapshot> policy_;
  // Weights not newer than the last ones: a new learner (one learner publishes each version
  // once, in order). Cleared when a caller gets them.
  bool restarted_ = false;
  uint64_t sequence_ = 0;
  size_t state_floats_ = 0;  // recurrent state per agent, from the RunSpec
};

}  // namespace swarm
