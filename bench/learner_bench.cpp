// learner_bench: the real trainers' updates on synthetic fragments (the cost of an update
// does not depend on what the data means), single-threaded, against one core's FMA peak
// measured in the same run (bench/machine.h):
//
//   PPO    PpoTrainer::Update at buffer 10240, minibatch 1024, 2 epochs, for the paper's
//          2 x 64 and Table 8's 3 x 128 tanh networks: samples/s per epoch = 2 x 10240 /
//          update time.
//   SAC    SacTrainer's gradient steps at batch 256 for 2 x 64 and Table 8's 2 x 256 and
//          2 x 128 + LSTM 128 ReLU networks: updates/s.
//
// Each is timed twice over. First plain (updates with nothing counted; the best of --reps
// runs): the throughput, and "whole update" = the update's GEMM flops / update time.
// Then with every nn::Gemm and nn::GemmBias call timed (bench/CMakeLists.txt links this
// binary with --wrap for the two, so every product a trainer runs goes through the
// wrappers below, which count 2 m n k flops from the operands' shapes and time the call):
// "GEMM phases" = those flops / the time inside those calls, the products' own rate, and
// their share of the update. Budgets (DESIGN.md, docs/benchmarks.md): GEMM phases >= 50% of
// peak; 3x128 PPO >= 100k samples/s per epoch.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "bench/machine.h"
#include "common/nn/gemm.h"
#include "common/rng.h"
#include "learner/trainer.h"

#if !defined(SWARM_GEMM_SYMBOL) || !defined(SWARM_GEMM_BIAS_SYMBOL)
#error "bench/CMakeLists.txt defines the mangled names of nn::Gemm and nn::GemmBias"
#endif

using swarm::bench::Clock;
using swarm::bench::Seconds;

namespace {

// What the wrappers have seen since the last Reset; they only count while `on`.
struct GemmCount {
  bool on = false;
  long calls = 0;
  double flops = 0, seconds = 0;
  void Reset(bool count) { *this = GemmCount{count, 0, 0, 0}; }
};
GemmCount gemm_count;

void Count(double m, double n, double k, Clock::time_point start) {
  gemm_count.seconds += Seconds(start, Clock::now());
  gemm_count.flops += 2 * m * n * k;
  ++gemm_count.calls;
}

}  // namespace

// The linker's names for the original functions (__real_) and for the calls to them
// (__wrap_): see --wrap in ld(1).
namespace swarm::nn {
using ConstRef = const Eigen::Ref<const Matrix>&;
void RealGemm(ConstRef a, bool transpose_a, ConstRef b, bool transpose_b, bool accumulate,
              Eigen::Ref<Matrix> c) __asm__("__real_" SWARM_GEMM_SYMBOL);
void RealGemmBias(ConstRef a, ConstRef b, const Eigen::Ref<const Vector>& bias,
                  Eigen::Ref<Matrix> c) __asm__("__real_" SWARM_GEMM_BIAS_SYMBOL);
void WrapGemm(ConstRef a, bool transpose_a, ConstRef b, bool transpose_b, bool accumulate,
              Eigen::Ref<Matrix> c) __asm__("__wrap_" SWARM_GEMM_SYMBOL);
void WrapGemmBias(ConstRef a, ConstRef b, const Eigen::Ref<const Vector>& bias,
                  Eigen::Ref<Matrix> c) __asm__("__wrap_" SWARM_GEMM_BIAS_SYMBOL);

void WrapGemm(ConstRef a, bool transpose_a, ConstRef b, bool transpose_b, bool accumulate,
              Eigen::Ref<Matrix> c) {
  if (!gemm_count.on) return RealGemm(a, transpose_a, b, transpose_b, accumulate, c);
  const auto start = Clock::now();
  RealGemm(a, transpose_a, b, transpose_b, accumulate, c);
  Count(c.rows(), c.cols(), transpose_a ? a.rows() : a.cols(), start);
}

void WrapGemmBias(ConstRef a, ConstRef b, const Eigen::Ref<const Vector>& bias,
                  Eigen::Ref<Matrix> c) {
  if (!gemm_count.on) return RealGemmBias(a, b, bias, c);
  const auto start = Clock::now();
  RealGemmBias(a, b, bias, c);
  Count(c.rows(), c.cols(), a.cols(), start);
}
}  // namespace swarm::nn

namespace {

constexpr double kGemmBudget = 0.50;     // GEMM phases >= 50% of peak
constexpr double kPpoBudget = 100000.0;  // 3x128 PPO >= 100k samples/s per epoch
constexpr int kObs = 121, kAct = 3;
constexpr int kSamples = 10240;  // one fragment of 64 steps x 160 agents

struct Options {
  int reps = 3;  // timed runs per figure, of each kind (the best is reported)
  bool strict = false;
  std::string only;  // "", "ppo" or "sac" (the peak is always measured)
};

Options Parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      o.reps = 1;
    } else if (a == "--strict") {
      o.strict = true;
    } else if (a == "--only" && i + 1 < argc) {
      o.only = argv[++i];
      if (o.only != "ppo" && o.only != "sac") {
        std::fprintf(stderr, "learner_bench: --only takes ppo or sac\n");
        std::exit(2);
      }
    } else if (a == "--reps" && i + 1 < argc) {
      o.reps = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr,
                   "usage: learner_bench [--quick] [--reps N] [--only ppo|sac] [--strict]\n");
      std::exit(2);
    }
  }
  return o;
}

swarm::Fragment Synthetic(int steps, int agents, int obs, uint64_t seed) {
  swarm::Rng rng(seed);
  swarm::Fragment f;
  f.steps = steps, f.agents = agents, f.obs_size = obs, f.act_size = kAct;
  f.obs.resize(static_cast<size_t>(steps + 1) * agents * obs);
  for (float& x : f.obs) x = static_cast<float>(rng.Normal());
  f.actions.resize(static_cast<size_t>(steps) * agents * kAct);
  for (float& x : f.actions) x = static_cast<float>(rng.Uniform(-1, 1));
  f.logp.assign(static_cast<size_t>(steps) * agents, -2.5f);
  f.rewards.resize(static_cast<size_t>(steps) * agents);
  for (float& x : f.rewards) x = static_cast<float>(rng.Uniform(0, 2));
  f.dones.assign(static_cast<size_t>(steps) * agents, 0);
  return f;
}

// "2x64": layers x width, as the paper names the networks.
std::string Name(const swarm::TrainConfig& c) {
  std::string name =
      std::to_string(c.network().hidden_size()) + "x" + std::to_string(c.network().hidden(0));
  if (c.network().lstm_size() > 0) name += "+LSTM" + std::to_string(c.network().lstm_size());
  return name;
}

struct Result {
  double update_seconds = 1e30;  // best plain update
  double gemm_flops = 0;         // per update
  long gemm_calls = 0;           // per update
  double gemm_seconds = 1e30;    // best time inside the products, per update
  double gemm_share = 0;         // of the update time, in the counted run with the best GEMM time
  double page_faults = 1e30;     // minor faults per plain update, the fewest
};

// Adds the fragment, then times Update: a warm-up, `reps` plain runs and `reps` counted ones.
// `steps` is what one Update does (gradient steps for SAC, 1 for PPO), for per-step figures.
Result Bench(const swarm::TrainConfig& config, int steps, const Options& o) {
  const auto t = swarm::MakeTrainer(config, kObs, kAct, 1);
  swarm::Fragment f = Synthetic(64, kSamples / 64, kObs, 2);
  const int lstm = config.network().lstm_size();
  if (lstm > 0)  // the state entering each sequence, as the actor stores it: zero
    f.initial_state.assign(64 / config.network().sequence_length() * f.agents * 2 * lstm, 0.0f);
  t->Add(f);
  t->Update(0);  // warm-up: sizes every buffer
  Result r;
  for (int pass = 0; pass < 2 * o.reps; ++pass) {
    const bool counted = pass >= o.reps;
    t->Add(f);
    gemm_count.Reset(counted);
    const long faults = swarm::bench::MinorFaults();
    const auto start = Clock::now();
    t->Update(0.5);
    const double seconds = Seconds(start, Clock::now()) / steps;
    if (counted) {
      r.gemm_flops = gemm_count.flops / steps;
      r.gemm_calls = gemm_count.calls / steps;
      if (gemm_count.seconds / steps < r.gemm_seconds) {
        r.gemm_seconds = gemm_count.seconds / steps;
        r.gemm_share = r.gemm_seconds / seconds;
      }
    } else {
      r.update_seconds = std::min(r.update_seconds, seconds);
      r.page_faults = std::min(r.page_faults, double(swarm::bench::MinorFaults() - faults) / steps);
    }
  }
  gemm_count.Reset(false);
  return r;
}

void PrintRates(const Result& r, double peak) {
  const double whole = r.gemm_flops / r.update_seconds * 1e-9;
  const double gemm = r.gemm_flops / r.gemm_seconds * 1e-9;
  std::printf(
      "      GEMM work %.1f MFLOP in %ld products per update; whole update %.1f GFLOP/s = "
      "%.1f%% of peak; GEMM phases %.1f GFLOP/s = %.1f%% of peak, %.0f%% of the update\n",
      r.gemm_flops * 1e-6, r.gemm_calls, whole, 100 * whole / peak, gemm, 100 * gemm / peak,
      100 * r.gemm_share);
}

// SAC with two ReLU layers of `width` (and an LSTM of `lstm`, 0 for none), batch 256, a
// replay of one fragment, `steps` gradient steps owed by each fragment.
swarm::TrainConfig SacConfig(int width, int lstm, int steps) {
  swarm::TrainConfig c;
  c.set_algorithm(swarm::SAC);
  c.mutable_network()->add_hidden(width);
  c.mutable_network()->add_hidden(width);
  c.mutable_network()->set_activation(swarm::RELU);
  c.mutable_network()->set_lstm_size(lstm);
  c.set_batch_size(256);
  c.set_buffer_size(kSamples);  // replay capacity: each fragment replaces the last
  c.mutable_sac()->set_steps_per_update(kSamples / steps);
  c.mutable_sac()->set_updates_per_step(1);
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = Parse(argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  swarm::bench::PrintMachine("learner_bench", o.reps);
  const double peak = swarm::bench::MeasurePeak(30);
  std::printf("\nPEAK  %s: %.1f GFLOP/s\n", swarm::bench::kPeakKernel, peak);

  struct Verdict {
    std::string what;
    bool ok;
  };
  std::vector<Verdict> verdicts;
  auto gemm_verdict = [&](const std::string& name, const Result& r) {
    const double fraction = r.gemm_flops / r.gemm_seconds * 1e-9 / peak;
    char line[160];
    std::snprintf(line, sizeof(line), "GEMM phases >= 50%% of peak: %s %.1f%%", name.c_str(),
                  100 * fraction);
    verdicts.push_back({line, fraction >= kGemmBudget});
  };

  for (const std::vector<int>& hidden :
       {std::vector<int>{64, 64}, std::vector<int>{128, 128, 128}}) {
    if (o.only == "sac") break;
    if (hidden.size() == 2)
      std::printf(
          "\nPPO   obs %d, act %d, tanh, buffer %d, minibatch 1024, 2 epochs (PpoTrainer)\n", kObs,
          kAct, kSamples);
    swarm::TrainConfig c;
    for (int h : hidden) c.mutable_network()->add_hidden(h);
    c.set_batch_size(1024);
    c.set_buffer_size(kSamples);
    c.mutable_ppo()->set_epochs(2);
    const Result r = Bench(c, 1, o);
    const double rate = 2 * kSamples / r.update_seconds;
    std::printf("  %-6s %.0f samples/s per epoch (update %.1f ms, %.0f page faults)\n",
                Name(c).c_str(), rate, r.update_seconds * 1e3, r.page_faults);
    PrintRates(r, peak);
    gemm_verdict("PPO " + Name(c), r);
    if (hidden.size() == 3) {
      char line[160];
      std::snprintf(line, sizeof(line), "3x128 PPO >= 100k samples/s per epoch: %.0f", rate);
      verdicts.push_back({line, rate >= kPpoBudget});
    }
  }

  if (o.only != "ppo")
    std::printf("\nSAC   obs %d, act %d, ReLU, batch 256, gradient steps of SacTrainer::Update\n",
                kObs, kAct);
  // SAC: section III.E's 2 x 64, Table 8's 2 x 256 and its customised 2 x 128 + LSTM 128
  // (16-step sequences, a batch of 16 of them).
  for (const auto& [hidden, lstm] : {std::pair{64, 0}, std::pair{256, 0}, std::pair{128, 128}}) {
    if (o.only == "ppo") break;
    const int steps = lstm > 0 ? 128 : 512;  // gradient steps owed by each fragment
    const swarm::TrainConfig c = SacConfig(hidden, lstm, steps);
    const Result r = Bench(c, steps, o);
    std::printf("  %-6s %.0f updates/s (%.0f us each, %.2f page faults)\n", Name(c).c_str(),
                1 / r.update_seconds, r.update_seconds * 1e6, r.page_faults);
    PrintRates(r, peak);
    gemm_verdict("SAC " + Name(c), r);
  }

  std::printf("\nloadavg:   %s at end\n", swarm::bench::LoadAverage().c_str());
  bool ok = true;
  for (const Verdict& v : verdicts) {
    std::printf("budget:    %s %s\n", v.what.c_str(), v.ok ? "PASS" : "OVER");
    ok = ok && v.ok;
  }
  return o.strict && !ok ? 1 : 0;
}
