// The DDS paths on their own, each side a process of its own (bench/dds_bench.sh runs them
// against ddsperf and the whole system):
//   dds_bench pub RUN BYTES SECONDS   Trajectory samples of BYTES through the actor channel
//   dds_bench sub RUN SECONDS         takes them through the learner channel; prints the
//                                     rate ("samples/s N  MB/s M")
//   dds_bench weights-pub RUN WIDTH N HZ    N policy versions of a 2 x WIDTH policy ("floats
//                                           F" first); "send V T"
//   dds_bench weights-sub RUN N             waits for each; "recv V T" (T: CLOCK_MONOTONIC ns,
//                                           shared by the processes of one host)
//   dds_bench config                  prints the built-in loopback configuration
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <thread>

#include "common/dds/channel.h"
#include "common/policy.h"

namespace {

using Clock = std::chrono::steady_clock;

long long MonotonicNs() {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1000000000LL + t.tv_nsec;
}

// A run of obs 121, act 3 (exp1a's) and, with `width` > 0, a PPO policy of two hidden layers
// of that width (64: the 2 x 64 policy, 12166 weights).
swarm::RunSpec Spec(const std::string& run, int width = 0) {
  swarm::RunSpec s;
  s.run_id = run;
  s.obs_size = 121;
  s.act_size = 3;
  if (width > 0) {
    s.config.mutable_network()->add_hidden(width);
    s.config.mutable_network()->add_hidden(width);
  }
  return s;
}

// One agent's trajectory of obs 121, act 3: about 500 bytes a step, steps chosen for BYTES.
swarm::Fragment FragmentOf(size_t bytes) {
  swarm::Fragment f;
  f.actor = 1;
  f.agents = 1;
  f.obs_size = 121;
  f.act_size = 3;
  f.steps = static_cast<int>(std::max<size_t>(1, bytes / (4 * (121 + 3 + 2) + 1)));
  f.obs.assign(static_cast<size_t>(f.steps + 1) * 121, 0.5f);
  f.actions.assign(static_cast<size_t>(f.steps) * 3, 0.1f);
  f.logp.assign(f.steps, -1.0f);
  f.rewards.assign(f.steps, 1.0f);
  f.dones.assign(f.steps, 0);
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "config") {  // the built-in configuration, for ddsperf
    std::puts(swarm::dds::LoopbackConfig());
    return 0;
  }
  try {
    if (mode == "pub" && argc == 5) {
      swarm::DdsActorChannel t(argv[2], 12345);
      const swarm::Fragment f = FragmentOf(std::strtoull(argv[3], nullptr, 10));
      const auto end = Clock::now() + std::chrono::seconds(std::atoi(argv[4]));
      long long sent = 0;
      while (Clock::now() < end && t.Write(f)) ++sent;  // as an actor's Publish(move(f))
      std::printf("sent %lld\n", sent);
      return 0;
    }
    if (mode == "sub" && argc == 4) {
      swarm::DdsLearnerChannel t(Spec(argv[2]));
      swarm::Fragment f;
      // Start counting at the first sample, so discovery does not count.
      while (!t.Take(&f, std::chrono::seconds(30))) {
      }
      const double seconds = std::atof(argv[3]);
      const auto start = Clock::now();
      long long n = 0, bytes = 0;
      while (std::chrono::duration<double>(Clock::now() - start).count() < seconds)
        if (t.Take(&f, std::chrono::milliseconds(100)))
          ++n, bytes += 4 * (f.obs.size() + f.actions.size() + f.logp.size() + f.rewards.size()) +
                        f.dones.size();
      const double s = std::chrono::duration<double>(Clock::now() - start).count();
      std::printf("samples/s %.0f  MB/s %.1f  sample_bytes %lld\n", n / s, bytes / s / 1e6,
                  n ? bytes / n : 0);
      return 0;
    }
    if (mode == "weights-pub" && argc == 6) {
      const swarm::RunSpec spec = Spec(argv[2], std::atoi(argv[3]));
      swarm::DdsLearnerChannel t(spec);
      const size_t floats = swarm::GaussianPolicy::CountWeights(spec);
      std::printf("floats %zu\n", floats);
      const int n = std::atoi(argv[4]);
      const double hz = std::atof(argv[5]);
      // Wait for the subscriber (a trajectory writer appears with its transport).
      std::this_thread::sleep_for(std::chrono::seconds(2));
      for (int v = 1; v <= n; ++v) {
        auto p = std::make_shared<swarm::PolicySnapshot>();
        p->version = v;
        p->weights.assign(floats, 0.25f);
        std::printf("send %d %lld\n", v, MonotonicNs());
        t.PublishPolicy(p);
        std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / hz));
      }
      std::fflush(stdout);
      std::this_thread::sleep_for(std::chrono::seconds(1));
      return 0;
    }
    if (mode == "weights-sub" && argc == 4) {
      swarm::DdsActorChannel t(argv[2], 777);
      const int n = std::atoi(argv[3]);
      int64_t last = 0;
      while (last < n) {
        const auto p = t.WaitPolicy(last + 1);
        if (!p) return 1;
        std::printf("recv %lld %lld\n", static_cast<long long>(p->version), MonotonicNs());
        last = p->version;
      }
      return 0;
    }
  } catch (const swarm::dds::DdsError& e) {
    std::fprintf(stderr, "dds_bench: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr,
               "usage: dds_bench pub RUN BYTES SECONDS | sub RUN SECONDS | weights-pub RUN "
               "WIDTH N HZ | weights-sub RUN N\n");
  return 2;
}
