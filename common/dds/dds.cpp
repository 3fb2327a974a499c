#include "common/dds/dds.h"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>

#include "common/allocator.h"
#include "common/log.h"

namespace swarm::dds {

dds_return_t Check(dds_return_t rc, const std::string& what) {
  if (rc < 0) throw DdsError(what + ": " + dds_strretcode(rc));
  return rc;
}

Entity::Entity(dds_entity_t handle, const std::string& what) : handle_(handle) {
  if (handle < 0) {
    handle_ = 0;
    Check(handle, what);
  }
}

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    Reset();
    handle_ = other.handle_;
    other.handle_ = 0;
  }
  return *this;
}

void Entity::Reset() {
  // Deleting a parent deletes its children: a child whose parent went first is already gone,
  // which dds_delete reports as a bad or deleted handle; anything else is worth a warning.
  if (handle_ > 0) {
    const dds_return_t rc = dds_delete(handle_);
    if (rc < 0 && rc != DDS_RETCODE_BAD_PARAMETER && rc != DDS_RETCODE_ALREADY_DELETED &&
        rc != DDS_RETCODE_PRECONDITION_NOT_MET)  // the library is already torn down
      spdlog::warn("dds_delete of entity {}: {}", handle_, dds_strretcode(rc));
  }
  handle_ = 0;
}

const char* LoopbackConfig() {
  return "<CycloneDDS><Domain id=\"any\">"
         "<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
         "<AllowMulticast>false</AllowMulticast>"
         "<MaxMessageSize>65500B</MaxMessageSize><FragmentSize>65000B</FragmentSize></General>"
         "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
         "<MaxAutoParticipantIndex>200</MaxAutoParticipantIndex>"
         "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>"
         "<Internal><SocketReceiveBufferSize min=\"4MiB\"/>"
         "<SocketSendBufferSize min=\"4MiB\"/>"
         // At most about two parts in flight per writer: the trajectory queue is the
         // learner's reader, and a writer that buffered 8 MiB (36 parts) aged its parts past
         // max_policy_lag (docs/benchmarks.md, "Policy lag").
         "<Watermarks><WhcHigh>512KiB</WhcHigh></Watermarks></Internal>"
         "</Domain></CycloneDDS>";
}

Participant::Participant(dds_domainid_t domain) {
  KeepLargeBlocks();  // samples of 100s of kB cross threads here
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri == nullptr || *uri == '\0') {
    loopback_ = true;
    static std::mutex mu;
    static std::map<dds_domainid_t, std::weak_ptr<Entity>> domains;
    std::lock_guard lock(mu);
    domain_ = domains[domain].lock();
    if (!domain_) {
      domain_ = std::make_shared<Entity>(dds_create_domain(domain, LoopbackConfig()),
                                         "dds_create_domain (built-in loopback configuration)");
      domains[domain] = domain_;
    }
  }
  security_ = SecurityDir();
  Qos qos;
  if (!security_.empty()) SetSecurity(security_, &qos);
  std::string what = loopback_ ? "dds_create_participant"
                               : std::string("dds_create_participant (CYCLONEDDS_URI=") + uri + ")";
  if (!security_.empty()) what += " with DDS Security from " + security_;
  participant_ = Entity(dds_create_participant(domain, qos.get(), nullptr), what);
}

std::string SecurityDir() {
  const char* dir = std::getenv("SWARM_SECURITY");
  return dir == nullptr ? "" : dir;
}

void SetSecurity(const std::string& dir, Qos* qos) {
  std::error_code ec;
  const std::filesystem::path base = std::filesystem::absolute(dir, ec);
  auto file = [&](const char* name) {
    const std::filesystem::path f = base / name;
    std::ifstream in(f);
    if (!in)
      throw DdsError("SWARM_SECURITY=" + dir + ": cannot read " + f.string() + " (" +
                     std::strerror(errno) + "); ./swarm certs DIR makes an identity directory");
    return "file:" + f.string();
  };
  struct Prop {
    const char* name;
    std::string value;
  };
  const Prop props[] = {
      {"dds.sec.auth.library.path", "dds_security_auth"},
      {"dds.sec.auth.library.init", "init_authentication"},
      {"dds.sec.auth.library.finalize", "finalize_authentication"},
      {"dds.sec.auth.identity_ca", file("ca.pem")},
      {"dds.sec.auth.identity_certificate", file("identity.pem")},
      {"dds.sec.auth.private_key", file("key.pem")},
      {"dds.sec.access.library.path", "dds_security_ac"},
      {"dds.sec.access.library.init", "init_access_control"},
      {"dds.sec.access.library.finalize", "finalize_access_control"},
      {"dds.sec.access.permissions_ca", file("ca.pem")},
      {"dds.sec.access.governance", file("governance.p7s")},
      {"dds.sec.access.permissions", file("permissions.p7s")},
      {"dds.sec.crypto.library.path", "dds_security_crypto"},
      {"dds.sec.crypto.library.init", "init_crypto"},
      {"dds.sec.crypto.library.finalize", "finalize_crypto"},
  };
  for (const Prop& p : props) dds_qset_prop(qos->get(), p.name, p.value.c_str());
}

Qos::Qos() : qos_(dds_create_qos()) {
  if (qos_ == nullptr) throw DdsError("dds_create_qos: out of memory");
}

void SetTopicQos(TopicQos kind, int depth, Qos* qos) {
  dds_qos_t* q = qos->get();
  switch (kind) {
    case TopicQos::kLatest:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case TopicQos::kStream:
      // A writer blocks (up to the blocking time, then retries) while the reader's bounded
      // queue is full: backpressure, nothing lost.
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(500));
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
      dds_qset_resource_limits(q, depth > 0 ? depth : DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                               depth > 0 ? depth : DDS_LENGTH_UNLIMITED);
      break;
    case TopicQos::kHeartbeat:
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      break;
  }
}

namespace {

Endpoint Make(bool writer, const Participant& p, const dds_topic_descriptor_t* type,
              const char* name, const std::string& partition, TopicQos kind, int depth) {
  Endpoint e;
  const std::string topic = std::string("topic ") + name;
  Qos topic_qos;
  SetTopicQos(kind, depth, &topic_qos);
  e.topic = Entity(dds_create_topic(p.get(), type, name, topic_qos.get(), nullptr),
                   "dds_create_topic " + std::string(name));
  Qos group_qos;
  dds_qset_partition1(group_qos.get(), partition.c_str());
  if (writer) {
    e.group = Entity(dds_create_publisher(p.get(), group_qos.get(), nullptr),
                     "dds_create_publisher for " + topic);
    e.entity = Entity(dds_create_writer(e.group.get(), e.topic.get(), topic_qos.get(), nullptr),
                      "dds_create_writer for " + topic);
  } else {
    e.group = Entity(dds_create_subscriber(p.get(), group_qos.get(), nullptr),
                     "dds_create_subscriber for " + topic);
    // A reader of the latest value may keep more than one: samples of other writers of the
    // same instance then do not replace the one it waits for before it takes them.
    Qos reader_qos;
    SetTopicQos(kind, depth, &reader_qos);
    if (kind == TopicQos::kLatest && depth > 1)
      dds_qset_history(reader_qos.get(), DDS_HISTORY_KEEP_LAST, depth);
    e.entity = Entity(dds_create_reader(e.group.get(), e.topic.get(), reader_qos.get(), nullptr),
                      "dds_create_reader for " + topic);
  }
  return e;
}

}  // namespace

Endpoint MakeWriter(const Participant& p, const dds_topic_descriptor_t* type, const char* name,
                    const std::string& partition, TopicQos kind, int depth) {
  return Make(true, p, type, name, partition, kind, depth);
}

Endpoint MakeReader(const Participant& p, const dds_topic_descriptor_t* type, const char* name,
                    const std::string& partition, TopicQos kind, int depth) {
  return Make(false, p, type, name, partition, kind, depth);
}

int MatchedReaders(dds_entity_t writer) {
  dds_publication_matched_status_t st;
  Check(dds_get_publication_matched_status(writer, &st), "dds_get_publication_matched_status");
  return static_cast<int>(st.current_count);
}

DataWait::DataWait(const Participant& p, dds_entity_t reader)
    : waitset_(dds_create_waitset(p.get()), "dds_create_waitset"),
      read_condition_(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition"),
      guard_(dds_create_guardcondition(p.get()), "dds_create_guardcondition") {
  Check(dds_waitset_attach(waitset_.get(), read_condition_.get(), 0), "dds_waitset_attach");
  Check(dds_waitset_attach(waitset_.get(), guard_.get(), 1), "dds_waitset_attach");
}

bool DataWait::Wait(std::chrono::milliseconds timeout) {
  const dds_return_t n = Check(
      dds_waitset_wait(waitset_.get(), nullptr, 0, DDS_MSECS(timeout.count())), "dds_waitset_wait");
  return n > 0;
}

void DataWait::Trigger() {
  Check(dds_set_guardcondition(guard_.get(), true), "dds_set_guardcondition");
}

}  // namespace swarm::dds
