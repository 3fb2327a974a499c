// Thin RAII over Cyclone DDS's C API: every handle deleted once, every return code checked
// (a failure throws DdsError naming the call), the QoS of DESIGN.md ("Topics and QoS") and
// the built-in loopback configuration ("Network defaults").
#pragma once

#include <dds/dds.h>

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>

namespace swarm::dds {

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws DdsError("what: <Cyclone's message>") when rc < 0; returns rc otherwise.
dds_return_t Check(dds_return_t rc, const std::string& what);

// An owned entity handle (participant, topic, reader, writer, waitset, condition).
class Entity {
 public:
  Entity() = default;
  // Takes ownership of `handle`; throws when it is an error code.
  Entity(dds_entity_t handle, const std::string& what);
  Entity(Entity&& other) noexcept : handle_(other.handle_) { other.handle_ = 0; }
  Entity& operator=(Entity&& other) noexcept;
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  ~Entity() { Reset(); }
  void Reset();
  dds_entity_t get() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }

 private:
  dds_entity_t handle_ = 0;
};

// The configuration every process uses unless CYCLONEDDS_URI is set: the loopback interface
// only, multicast off, unicast discovery on 127.0.0.1 with automatic participant indices,
// and message, fragment and socket-buffer sizes for 64-256 KiB samples (FACTS.md).
const char* LoopbackConfig();

class Qos;

// The DDS Security identity directory of this process: SWARM_SECURITY (every binary's
// --security DIR sets it), empty when unset (no security).
std::string SecurityDir();
// Sets the participant QoS properties of Cyclone's security plugins (authentication, access
// control, cryptography) from an identity directory as ./swarm certs writes it: ca.pem,
// identity.pem, key.pem, governance.p7s, permissions.p7s. Throws DdsError naming a file that
// cannot be read.
void SetSecurity(const std::string& dir, Qos* qos);

// A domain participant. With CYCLONEDDS_URI set (and not empty) Cyclone reads it; otherwise
// the domain is created from LoopbackConfig(), never from Cyclone's own default. Participants
// of one process on one domain share that domain. With SecurityDir() set, the participant
// authenticates with that identity and obeys its governance and permissions.
class Participant {
 public:
  explicit Participant(dds_domainid_t domain = 0);
  dds_entity_t get() const { return participant_.get(); }
  // Whether the built-in loopback configuration is in use.
  bool loopback_default() const { return loopback_; }
  // The identity directory in use (empty: no security).
  const std::string& security() const { return security_; }

 private:
  std::shared_ptr<Entity> domain_;
  Entity participant_;
  bool loopback_ = false;
  std::string security_;
};

// The QoS of each topic (DESIGN.md): `kLatest` is reliable, transient-local, keep-last 1
// (RunSpec, PolicyWeights); `kStream` reliable, volatile, keep-all within `depth` samples
// (Trajectory: backpressure instead of loss); `kHeartbeat` best-effort, volatile, keep-last 1
// (ActorStatus).
enum class TopicQos { kLatest, kStream, kHeartbeat };

// Owned dds_qos_t.
class Qos {
 public:
  Qos();
  ~Qos() { dds_delete_qos(qos_); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

// Fills `qos` for a topic of kind `kind`; `depth` bounds a stream's samples per instance. A
// kLatest reader keeps `depth` samples per instance when depth > 1 (writers keep 1).
void SetTopicQos(TopicQos kind, int depth, Qos* qos);

// A topic with its publisher or subscriber in `partition`, and one writer or reader.
struct Endpoint {
  Entity topic, group, entity;  // group: the publisher or subscriber
};
Endpoint MakeWriter(const Participant& p, const dds_topic_descriptor_t* type, const char* name,
                    const std::string& partition, TopicQos kind, int depth = 0);
Endpoint MakeReader(const Participant& p, const dds_topic_descriptor_t* type, const char* name,
                    const std::string& partition, TopicQos kind, int depth = 0);

// Matched readers of a writer.
int MatchedReaders(dds_entity_t writer);

// Waits until `reader` has data (or `guard` is triggered, or the timeout passes). True when
// data may be there.
class DataWait {
 public:
  DataWait() = default;
  DataWait(const Participant& p, dds_entity_t reader);
  bool Wait(std::chrono::milliseconds timeout);
  // Wakes every Wait (for Close).
  void Trigger();

 private:
  Entity waitset_, read_condition_, guard_;
};

}  // namespace swarm::dds
