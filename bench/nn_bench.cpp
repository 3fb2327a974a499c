// nn_bench: the networks' performance budgets (DESIGN.md "Performance budgets",
// docs/benchmarks.md), each as a ratio against one core's FMA peak measured in the same run.
//
//   PEAK   one core's single-precision FMA rate (bench/machine.h, shared with
//          learner_bench).
//   GEMM   the layer products at batch 1024 (one column per sample): forward y = W x,
//          weight gradient dW += dy x^T and input gradient dx = W^T dy, for 128x128, 64x64,
//          128x121 (the first layer on 121 observations) and 256x256 layers; nn::Gemm
//          (what the layers use) against Eigen's own product expression, whole batch and
//          chunked by 256 columns. Budget: nn::Gemm >= 50% of peak at 128x128 and 64x64.
//   PPO    a PPO update as learner/ will run it: actor Mlp 121 -> hidden -> 3 (tanh) and
//          critic Mlp 121 -> hidden -> 1, diagonal Gaussian head, clipped surrogate, entropy
//          bonus, value loss, gradient clipping and Adam, minibatches of 1024 drawn without
//          replacement from a buffer of 10240, 2 epochs. samples/s per epoch = 10240 /
//          epoch time. "network phases" are the Mlp Forward/Backward calls, which are the
//          GEMMs plus bias and activation passes; their rate counts only GEMM flops.
//          Budgets: 3x128 >= 100k samples/s per epoch; its network phases >= 50% of peak.
//
// Single-threaded. Times are steady_clock; each figure is the best of several repetitions
// (--reps N, default 5: 10N peak runs, 4N GEMM blocks, 2N two-epoch PPO updates), because
// the 2-core machine is shared with builds and the best run is the least disturbed one.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <string>
#include <vector>

#include "bench/machine.h"
#include "common/nn/adam.h"
#include "common/nn/gaussian.h"
#include "common/nn/gemm.h"
#include "common/nn/mlp.h"
#include "common/nn/parameters.h"
#include "common/rng.h"

namespace {

using swarm::Rng;
using swarm::bench::Clock;
using swarm::bench::MinorFaults;
using swarm::bench::Seconds;
using swarm::nn::Matrix;
using swarm::nn::Vector;

constexpr double kGemmBudget = 0.50;     // GEMM phases >= 50% of peak
constexpr double kPpoBudget = 100000.0;  // 3x128 PPO >= 100k samples/s per epoch
constexpr int kBatch = 1024;             // minibatch
constexpr int kBuffer = 10240;           // samples per update
constexpr int kObs = 121, kAct = 3;

struct Options {
  int reps = 5;  // repetitions per figure (best is reported)
  bool quick = false;
  bool strict = false;
  std::string only;  // "", "peak", "gemm" or "ppo" (the peak is always measured)
};

Options Parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      o.quick = true;
      o.reps = 1;
    } else if (a == "--strict") {
      o.strict = true;
    } else if (a == "--only" && i + 1 < argc) {
      o.only = argv[++i];
      if (o.only != "peak" && o.only != "gemm" && o.only != "ppo") {
        std::fprintf(stderr, "nn_bench: --only takes peak, gemm or ppo\n");
        std::exit(2);
      }
    } else if (a == "--reps" && i + 1 < argc) {
      o.reps = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr,
                   "usage: nn_bench [--quick] [--reps N] [--only peak|gemm|ppo] [--strict]\n");
      std::exit(2);
    }
  }
  return o;
}

Matrix Random(Eigen::Index rows, Eigen::Index cols, Rng* rng) {
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng->Normal());
  return m;
}

// Seconds per call of f: calls in blocks of at least 5 ms, best of 4 x reps blocks.
template <class F>
double TimePerCall(F&& f, int reps) {
  f();
  f();
  int calls = 1;
  for (;;) {
    const auto a = Clock::now();
    for (int i = 0; i < calls; ++i) f();
    if (Seconds(a, Clock::now()) >= 0.005) break;
    calls *= 2;
  }
  double best = 1e30;
  for (int r = 0; r < 4 * reps; ++r) {
    const auto a = Clock::now();
    for (int i = 0; i < calls; ++i) f();
    best = std::min(best, Seconds(a, Clock::now()) / calls);
  }
  return best;
}

// ---- GEMM ----

void PrintGemm(const char* layer, const char* product, const char* variant, double flops,
               double seconds, double peak) {
  const double rate = flops / seconds * 1e-9;
  std::printf("  %-8s %-16s %-30s %7.1f GFLOP/s  %5.1f%% of peak\n", layer, product, variant, rate,
              100 * rate / peak);
}

// Returns the worst nn::Gemm rate of the layer (what the layers run).
double BenchLayer(int out, int in, double peak, const Options& o) {
  Rng rng(static_cast<uint64_t>(out) * 1000 + in);
  const Matrix w = Random(out, in, &rng), x = Random(in, kBatch, &rng);
  const Matrix dy = Random(out, kBatch, &rng);
  Matrix y(out, kBatch), dw = Matrix::Zero(out, in), dx(in, kBatch);
  const double flops = 2.0 * out * in * kBatch;
  char layer[32];
  std::snprintf(layer, sizeof(layer), "%dx%d", out, in);
  using swarm::nn::Gemm;
  double worst = 1e30;
  auto ours = [&](const char* product, const char* variant, auto&& f) {
    const double t = TimePerCall(f, o.reps);
    PrintGemm(layer, product, variant, flops, t, peak);
    worst = std::min(worst, flops / t * 1e-9);
  };
  auto eigen = [&](const char* product, const char* variant, auto&& f) {
    PrintGemm(layer, product, variant, flops, TimePerCall(f, o.reps), peak);
  };
  auto chunked = [&](int chunk, auto&& product) {
    for (int s = 0; s < kBatch; s += chunk) product(s, std::min(chunk, kBatch - s));
  };
  ours("forward W x", "nn::Gemm", [&] { Gemm(w, false, x, false, false, y); });
  eigen("forward W x", "Eigen y.noalias() = W * x", [&] { y.noalias() = w * x; });
  ours("dW += dy x^T", "nn::Gemm whole batch", [&] { Gemm(dy, false, x, true, true, dw); });
  ours("dW += dy x^T", "nn::Gemm chunks of 256", [&] {
    chunked(256, [&](int s, int n) {
      Gemm(dy.middleCols(s, n), false, x.middleCols(s, n), true, true, dw);
    });
  });
  eigen("dW += dy x^T", "Eigen whole batch", [&] { dw.noalias() += dy * x.transpose(); });
  eigen("dW += dy x^T", "Eigen chunks of 256", [&] {
    chunked(256, [&](int s, int n) {
      dw.noalias() += dy.middleCols(s, n) * x.middleCols(s, n).transpose();
    });
  });
  ours("dx = W^T dy", "nn::Gemm", [&] { Gemm(w, true, dy, false, false, dx); });
  eigen("dx = W^T dy", "Eigen dx.noalias() = W^T dy", [&] { dx.noalias() = w.transpose() * dy; });
  return worst;
}

// ---- PPO ----

struct PpoResult {
  double epoch_rate[2];  // samples/s per epoch
  double network_rate;   // GEMM GFLOP/s over the network phases
  double network_share;  // network phases / update time
  long page_faults;      // minor page faults during the timed epochs
};

// GEMM flops of one Forward + Backward of the Mlp per sample: forward and dW for every
// layer, dx for all but the first (Backward is called without dx).
double MlpGemmFlopsPerSample(const swarm::nn::Mlp& net) {
  double flops = 0;
  for (size_t l = 0; l < net.layers().size(); ++l) {
    const double mac = static_cast<double>(net.layers()[l].in()) * net.layers()[l].out();
    flops += 2 * mac * (l == 0 ? 2 : 3);
  }
  return flops;
}

PpoResult BenchPpo(const std::vector<int>& hidden, const Options& o) {
  using namespace swarm::nn;
  Rng rng(42);
  Mlp actor(kObs, hidden, kAct, Activation::kTanh, &rng, 0.01f);
  Mlp critic(kObs, hidden, 1, Activation::kTanh, &rng, 1.0f);
  Tensor log_std = ZeroTensor(kAct, 1);
  ParameterSet params;
  actor.Register(&params);
  critic.Register(&params);
  params.Add(&log_std);
  Adam adam(&params);

  // The rollout buffer.
  const Matrix obs = Random(kObs, kBuffer, &rng);
  const Matrix actions = Random(kAct, kBuffer, &rng) * 0.5f;
  Vector old_logp(kBuffer), advantages(kBuffer), returns(kBuffer);
  {
    Vector ls = Vector::Zero(kAct);
    Vector lp;
    Matrix mean;
    actor.Infer(obs, &mean);
    GaussianLogProb(mean, ls, actions, &lp);
    old_logp = lp;
    for (int i = 0; i < kBuffer; ++i) {
      advantages(i) = static_cast<float>(rng.Normal());
      returns(i) = static_cast<float>(rng.Normal());
    }
  }

  const float clip = 0.2f, entropy_coef = 0.01f, value_coef = 0.5f;
  std::vector<int> order(kBuffer);
  std::iota(order.begin(), order.end(), 0);
  Matrix x(kObs, kBatch), a(kAct, kBatch), dmean, dv(1, kBatch);
  Vector mb_old(kBatch), mb_adv(kBatch), mb_ret(kBatch), logp, dlogp(kBatch), ls(kAct), dls(kAct);
  double network_seconds = 0;

  auto minibatch = [&](int start) {
    for (int k = 0; k < kBatch; ++k) {
      const int s = order[start + k];
      x.col(k) = obs.col(s);
      a.col(k) = actions.col(s);
      mb_old(k) = old_logp(s);
      mb_adv(k) = advantages(s);
      mb_ret(k) = returns(s);
    }
    params.ZeroGrad();
    ls = log_std.value.col(0);
    auto t0 = Clock::now();
    const Matrix& mean = actor.Forward(x);
    network_seconds += Seconds(t0, Clock::now());
    // Clipped surrogate: L = -mean_j min(r_j A_j, clip(r_j) A_j), r = exp(logp - old).
    GaussianLogProb(mean, ls, a, &logp);
    for (int k = 0; k < kBatch; ++k) {
      const float r = std::exp(logp(k) - mb_old(k));
      const bool clipped = (mb_adv(k) > 0 && r > 1 + clip) || (mb_adv(k) < 0 && r < 1 - clip);
      dlogp(k) = clipped ? 0.0f : -mb_adv(k) * r / kBatch;
    }
    dls.setZero();
    GaussianLogProbBackward(mean, ls, a, dlogp, &dmean, &dls);
    GaussianEntropyBackward(ls, -entropy_coef, &dls);
    log_std.grad.col(0) += dls;
    t0 = Clock::now();
    actor.Backward(dmean);
    const Matrix& v = critic.Forward(x);
    network_seconds += Seconds(t0, Clock::now());
    for (int k = 0; k < kBatch; ++k) dv(0, k) = value_coef * 2 * (v(0, k) - mb_ret(k)) / kBatch;
    t0 = Clock::now();
    critic.Backward(dv);
    network_seconds += Seconds(t0, Clock::now());
    params.ClipGradNorm(0.5f);
    adam.Step(3e-4f);
  };

  // Warm-up: one minibatch sizes every buffer.
  minibatch(0);
  PpoResult best{{0, 0}, 0, 0, 0};
  double best_total = 1e30;
  for (int rep = 0; rep < 2 * o.reps; ++rep) {
    network_seconds = 0;
    const long faults = MinorFaults();
    double epoch_seconds[2];
    for (int epoch = 0; epoch < 2; ++epoch) {
      const auto start = Clock::now();
      for (int i = kBuffer - 1; i > 0; --i)
        std::swap(order[i], order[rng.Below(static_cast<uint64_t>(i) + 1)]);
      for (int s = 0; s + kBatch <= kBuffer; s += kBatch) minibatch(s);
      epoch_seconds[epoch] = Seconds(start, Clock::now());
    }
    const double total = epoch_seconds[0] + epoch_seconds[1];
    if (total < best_total) {
      best_total = total;
      const double flops =
          2.0 * kBuffer * (MlpGemmFlopsPerSample(actor) + MlpGemmFlopsPerSample(critic));
      best = PpoResult{{kBuffer / epoch_seconds[0], kBuffer / epoch_seconds[1]},
                       flops / network_seconds * 1e-9,
                       network_seconds / total,
                       MinorFaults() - faults};
    }
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = Parse(argc, argv);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  swarm::bench::PrintMachine("nn_bench", o.reps);

  const double peak = swarm::bench::MeasurePeak(std::max(30, 10 * o.reps));
  std::printf("\nPEAK  %s: %.1f GFLOP/s\n", swarm::bench::kPeakKernel, peak);

  const bool run_gemm = o.only.empty() || o.only == "gemm";
  const bool run_ppo = o.only.empty() || o.only == "ppo";
  bool gemm_ok = true, ppo_gemm_ok = true, ppo_ok = true;
  double gemm_worst = 0;
  if (run_gemm) {
    std::printf("\nGEMM  batch %d, rates from the best of %d blocks of >= 5 ms\n", kBatch,
                4 * o.reps);
    const double gemm128 = BenchLayer(128, 128, peak, o);
    const double gemm64 = BenchLayer(64, 64, peak, o);
    BenchLayer(128, 121, peak, o);
    if (!o.quick) BenchLayer(256, 256, peak, o);
    gemm_worst = std::min(gemm128, gemm64);
    gemm_ok = gemm_worst >= kGemmBudget * peak;
  }

  PpoResult ppo3x128{};
  if (run_ppo) {
    std::printf("\nPPO   buffer %d, minibatch %d, 2 epochs, obs %d, act %d, tanh\n", kBuffer,
                kBatch, kObs, kAct);
    for (const std::vector<int>& hidden :
         {std::vector<int>{64, 64}, std::vector<int>{128, 128, 128}}) {
      const PpoResult r = BenchPpo(hidden, o);
      std::string name;
      for (int h : hidden) {
        if (!name.empty()) name += 'x';
        name += std::to_string(h);
      }
      std::printf(
          "  hidden %-12s epoch 1 %8.0f, epoch 2 %8.0f samples/s; network phases %6.1f "
          "GFLOP/s (%4.1f%% of peak), %4.1f%% of update time, %ld page faults\n",
          name.c_str(), r.epoch_rate[0], r.epoch_rate[1], r.network_rate,
          100 * r.network_rate / peak, 100 * r.network_share, r.page_faults);
      if (hidden.size() == 3) ppo3x128 = r;
    }
    ppo_gemm_ok = ppo3x128.network_rate >= kGemmBudget * peak;
    ppo_ok = std::min(ppo3x128.epoch_rate[0], ppo3x128.epoch_rate[1]) >= kPpoBudget;
  }

  std::printf("\nloadavg:   %s at end\n", swarm::bench::LoadAverage().c_str());
  if (run_gemm)
    std::printf(
        "budget:    GEMM phases >= 50%% of peak: layer products (128x128, 64x64, worst) "
        "%.1f%% %s\n",
        100 * gemm_worst / peak, gemm_ok ? "PASS" : "OVER");
  if (run_ppo) {
    std::printf("budget:    GEMM phases >= 50%% of peak: 3x128 PPO network phases %.1f%% %s\n",
                100 * ppo3x128.network_rate / peak, ppo_gemm_ok ? "PASS" : "OVER");
    std::printf("budget:    3x128 PPO >= 100k samples/s per epoch: %.0f (slower epoch) %s\n",
                std::min(ppo3x128.epoch_rate[0], ppo3x128.epoch_rate[1]), ppo_ok ? "PASS" : "OVER");
  }
  return o.strict && !(gemm_ok && ppo_gemm_ok && ppo_ok) ? 1 : 0;
}
