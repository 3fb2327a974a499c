// A hostile publisher for the integration tests, on the partition of run RUN:
//   bad_publisher RUN STEPS     one trajectory sample of each kind the learner must drop,
//                               each from its own incarnation: NaN values, wrong sizes, a
//                               foreign run id, a stale policy version, oversized sequences,
//                               and out-of-range actions.
//   bad_publisher RUN weights   PolicyWeights with the run's id, the learner's weight count,
//                               NaN values and a version 1000 above the learner's, ten times
//                               a second for 5 s; then one sample of the wrong size, one of
//                               plausible finite weights, a RunSpec of another learner and
//                               one with a negative arena size.
//   bad_publisher RUN STEPS|weights --blind
//                               the same without reading the run's RunSpec and weights
//                               first (a participant that cannot read them)
// It logs what it sent.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/channel.h"
#include "common/dds/dds.h"
#include "common/log.h"
#include "idl/swarm.h"

namespace {

// SWARM_TIME_SCALE (set by the tests of a sanitizer build, whose processes run several times
// slower): how much longer to give the others to take what was sent.
std::chrono::milliseconds Scaled(int ms) {
  const char* s = std::getenv("SWARM_TIME_SCALE");
  const int scale = s != nullptr ? std::max(1, std::atoi(s)) : 1;
  return std::chrono::milliseconds(ms * scale);
}

// A learner that drains its queue slowly makes a reliable write time out: backpressure, as
// the actors meet it; try again, 120 times (each waits the topic's blocking time).
void Write(dds_entity_t writer, const void* sample, const char* what) {
  for (int i = 0;; ++i) {
    const dds_return_t rc = dds_write(writer, sample);
    if (rc != DDS_RETCODE_TIMEOUT || i == 120) {
      swarm::dds::Check(rc, what);
      return;
    }
  }
}

template <typename Seq, typename T>
void Alias(Seq* s, std::vector<T>* v) {
  s->_maximum = s->_length = static_cast<uint32_t>(v->size());
  s->_buffer = v->data();
  s->_release = false;
}

}  // namespace

// Publishes hostile weights and a foreign RunSpec (see the top); `spec` and `latest` are the
// learner's.
int Weights(const std::string& run, const swarm::RunSpec& spec,
            const swarm::PolicySnapshot& latest) {
  swarm::dds::Participant p;
  // Each writer on its own: with an actor's identity, DDS Security refuses both.
  auto writer = [&](const dds_topic_descriptor_t* type, const char* name) {
    try {
      return swarm::dds::MakeWriter(p, type, name, swarm::PartitionOf(run),
                                    swarm::dds::TopicQos::kLatest);
    } catch (const swarm::dds::DdsError& e) {
      spdlog::error("cannot write {}: {}", name, e.what());
      return swarm::dds::Endpoint{};
    }
  };
  const swarm::dds::Endpoint w = writer(&swarm_wire_PolicyWeights_desc, "swarm_PolicyWeights");
  const swarm::dds::Endpoint sw = writer(&swarm_wire_RunSpec_desc, "swarm_RunSpec");
  if (!w.entity || !sw.entity) return 3;
  std::string run_id = run;
  auto send = [&](std::vector<float> weights, int64_t version, const char* what) {
    std::vector<float> mean = latest.obs_mean, inv_std = latest.obs_inv_std;
    swarm_wire_PolicyWeights m{};
    m.run_id = run_id.data();
    m.version = version;
    m.progress = 0.5f;
    Alias(&m.weights, &weights);
    Alias(&m.obs_mean, &mean);
    Alias(&m.obs_inv_std, &inv_std);
    Write(w.entity.get(), &m, "dds_write PolicyWeights");
    spdlog::info("sent {} weights v{}", what, version);
  };
  const size_t n = latest.weights.size();
  for (int i = 0; i < 50; ++i) {
    send(std::vector<float>(n, std::nanf("")), latest.version + 1000 + i, "NaN");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  // Three of each, 100 ms apart: the learner's own weights share the readers' 8 samples.
  for (int i = 0; i < 3; ++i) {
    send(std::vector<float>(n + 7, 0.1f), latest.version + 2000 + i, "wrong-size");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (int i = 0; i < 3; ++i) {
    send(std::vector<float>(n, 0.1f), latest.version + 3000 + i, "plausible");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  // A valid RunSpec of another learner, then one whose scenario no file could hold.
  auto send_spec = [&](const swarm::Scenario& s, uint64_t learner, const char* what) {
    std::string scenario = s.SerializeAsString(), config = spec.config.SerializeAsString();
    swarm_wire_RunSpec r{};
    r.run_id = run_id.data();
    r.learner = learner;
    r.obs_size = static_cast<uint32_t>(spec.obs_size);
    r.act_size = static_cast<uint32_t>(spec.act_size);
    r.scenario = {static_cast<uint32_t>(scenario.size()), static_cast<uint32_t>(scenario.size()),
                  reinterpret_cast<uint8_t*>(scenario.data()), false};
    r.config = {static_cast<uint32_t>(config.size()), static_cast<uint32_t>(config.size()),
                reinterpret_cast<uint8_t*>(config.data()), false};
    Write(sw.entity.get(), &r, "dds_write RunSpec");
    spdlog::info("sent {} RunSpec of learner {:016x}", what, learner);
  };
  send_spec(spec.scenario, spec.learner ^ 0xbad, "a");
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  swarm::Scenario invalid = spec.scenario;
  invalid.set_arena_size(-1);
  send_spec(invalid, spec.learner ^ 0xbad2, "an invalid");
  std::this_thread::sleep_for(Scaled(1000));
  return 0;
}

int main(int argc, char** argv) {
  swarm::log::Init("bad_publisher");
  const bool blind = argc == 4 && std::string(argv[3]) == "--blind";
  if (argc != 3 && !blind) {
    spdlog::error("usage: bad_publisher RUN STEPS|weights [--blind]");
    return 2;
  }
  const std::string run = argv[1];
  // The run's RunSpec (observation size) and latest weights, so that only the intended field
  // is wrong; --blind: without them (a participant that cannot read them), 3 observations
  // and 100 weights.
  swarm::RunSpec spec;
  std::shared_ptr<const swarm::PolicySnapshot> latest;
  if (blind) {
    spec.obs_size = 3;
    auto w = std::make_shared<swarm::PolicySnapshot>();
    w->weights.assign(100, 0.0f);
    latest = w;
  } else {
    std::atomic<bool> stop{false};
    swarm::DdsActorChannel reader(run, 0x1000);
    std::thread timeout([&] {  // 10 s at most
      for (int i = 0; i < 200 && !stop; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      stop = true;
    });
    const bool got = reader.WaitRunSpec(&spec, stop);
    if (got) latest = reader.WaitPolicy(0, std::chrono::seconds(5));
    stop = true;
    timeout.join();
    if (!got || !latest) {
      spdlog::error("no RunSpec or no weights for run {}", run);
      return 1;
    }
  }
  if (std::string(argv[2]) == "weights") return Weights(run, spec, *latest);
  const uint32_t steps = static_cast<uint32_t>(std::atoi(argv[2])), agents = 2, act = 3;
  const uint32_t obs = static_cast<uint32_t>(spec.obs_size);
  swarm::dds::Participant p;
  const swarm::dds::Endpoint w =
      swarm::dds::MakeWriter(p, &swarm_wire_Trajectory_desc, "swarm_Trajectory",
                             swarm::PartitionOf(run), swarm::dds::TopicQos::kStream, 16);
  for (int i = 0; i < 100 && swarm::dds::MatchedReaders(w.entity.get()) == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (swarm::dds::MatchedReaders(w.entity.get()) == 0) {
    spdlog::error("no learner on run {}", run);
    return 1;
  }
  struct Case {
    const char* name;
    uint64_t actor;
  };
  const Case cases[] = {{"nan", 0x1001},   {"sizes", 0x1002},     {"run-id", 0x1003},
                        {"stale", 0x1004}, {"oversized", 0x1005}, {"range", 0x1006}};
  for (const Case& c : cases) {
    const std::string name = c.name;
    const uint32_t s = name == "oversized" ? steps * 64 : steps;
    std::vector<float> o(static_cast<size_t>(s + 1) * agents * obs, 0.5f),
        a(static_cast<size_t>(s) * agents * act, 0.1f), lp(static_cast<size_t>(s) * agents, -1.0f),
        r(static_cast<size_t>(s) * agents, 1.0f), none;
    std::vector<uint8_t> d(static_cast<size_t>(s) * agents, 0);
    if (name == "nan") r[3] = std::nanf("");
    if (name == "sizes") o.resize(o.size() - 5);
    if (name == "range") a[1] = 1e9f;
    swarm_wire_Trajectory t{};
    t.actor = c.actor;
    std::string run_id = name == "run-id" ? run + "-foreign" : run;
    t.run_id = run_id.data();
    t.sequence_number = 0;
    t.policy_version = name == "stale" ? -1000 : 0;
    t.steps = s;
    t.agents = agents;
    t.obs_size = obs;
    t.act_size = act;
    t.part = 0;
    t.parts = 1;
    Alias(&t.obs, &o);
    Alias(&t.actions, &a);
    Alias(&t.logp, &lp);
    Alias(&t.rewards, &r);
    Alias(&t.dones, &d);
    Alias(&t.final_obs, &none);
    Alias(&t.episode_returns, &none);
    Alias(&t.initial_state, &none);
    Write(w.entity.get(), &t, "dds_write Trajectory");
    spdlog::info("sent {}", c.name);
  }
  // Let the reliable protocol deliver before the participant goes.
  std::this_thread::sleep_for(Scaled(1000));
  return 0;
}
