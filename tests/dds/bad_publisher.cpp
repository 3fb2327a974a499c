// A hostile publisher for the integration tests: on the partition of run RUN it sends one
// trajectory sample of each kind the learner must drop, each from its own incarnation:
// NaN values, wrong sizes, a foreign run id, a stale policy version, oversized sequences, and
// out-of-range actions. Then one good-looking duplicate sequence number. It prints what it
// sent.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/channel.h"
#include "common/dds/dds.h"
#include "common/log.h"
#include "idl/swarm.h"

namespace {

template <typename Seq, typename T>
void Alias(Seq* s, std::vector<T>* v) {
  s->_maximum = s->_length = static_cast<uint32_t>(v->size());
  s->_buffer = v->data();
  s->_release = false;
}

}  // namespace

int main(int argc, char** argv) {
  swarm::log::Init("bad_publisher");
  if (argc != 3) {
    spdlog::error("usage: bad_publisher RUN STEPS");
    return 2;
  }
  const std::string run = argv[1];
  const uint32_t steps = static_cast<uint32_t>(std::atoi(argv[2])), agents = 2, act = 3;
  // The run's observation size, from its RunSpec, so that only the intended field is wrong.
  swarm::RunSpec spec;
  {
    std::atomic<bool> stop{false};
    swarm::DdsActorChannel reader(run, 0x1000);
    std::thread timeout([&] {  // 10 s at most
      for (int i = 0; i < 200 && !stop; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      stop = true;
    });
    const bool got = reader.WaitRunSpec(&spec, stop);
    stop = true;
    timeout.join();
    if (!got) {
      spdlog::error("no RunSpec for run {}", run);
      return 1;
    }
  }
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
    swarm::dds::Check(dds_write(w.entity.get(), &t), "dds_write");
    std::printf("sent %s\n", c.name);
  }
  // Let the reliable protocol deliver before the participant goes.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  return 0;
}
