// The machine a benchmark runs on, as nn_bench and learner_bench report it: its description
// at the top of the report, its load and page-fault counters, and one core's FMA peak, the
// reference every GEMM rate is divided by (DESIGN.md "Performance budgets": ratios against
// a reference measured in the same run).
//
// PEAK is kChains independent chains of vector FMAs (16 zmm with AVX-512, as -march=native
// gives on the reference machine; 12 ymm with AVX2), all in registers:
// 2 x lanes x chains x iterations / time, best of many short runs.
#pragma once

#include <sys/resource.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numeric>
#include <string>
#include <thread>

#if defined(__AVX512F__) || defined(__AVX2__)
#include <immintrin.h>
#endif

// Set per target by bench/CMakeLists.txt.
#ifndef SWARM_BENCH_FLAGS
#define SWARM_BENCH_FLAGS "(unknown)"
#endif
#ifndef SWARM_BENCH_BUILD_TYPE
#define SWARM_BENCH_BUILD_TYPE "(unknown)"
#endif
#ifndef SWARM_BENCH_COMPILER
#define SWARM_BENCH_COMPILER "(unknown)"
#endif

namespace swarm::bench {

using Clock = std::chrono::steady_clock;

inline double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// The value of the first /proc/cpuinfo line starting with key.
inline std::string CpuInfo(const std::string& key) {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) {
      const size_t colon = line.find(':');
      return colon == std::string::npos ? "" : line.substr(colon + 2);
    }
  return "(unknown)";
}

inline long MinorFaults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

inline std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

// The report's header: what ran, on what, built how, and how busy the machine was.
inline void PrintMachine(const char* bench, int reps) {
  std::printf("%s  (docs/benchmarks.md)\n", bench);
  std::printf("cpu:       %s (family %s, model %s), %u logical cpus\n",
              CpuInfo("model name").c_str(), CpuInfo("cpu family").c_str(),
              CpuInfo("model\t").c_str(), std::thread::hardware_concurrency());
  std::printf("compiler:  %s, build type %s, Eigen %d.%d.%d\n", SWARM_BENCH_COMPILER,
              SWARM_BENCH_BUILD_TYPE, EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION,
              EIGEN_MINOR_VERSION);
  std::printf("flags:     %s\n", SWARM_BENCH_FLAGS);
  std::printf("SIMD:      %s\n", Eigen::SimdInstructionSetsInUse());
  std::printf("threads:   1; best of %d repetitions per figure\n", reps);
  std::printf("loadavg:   %s at start\n", LoadAverage().c_str());
  if (std::atof(LoadAverage().c_str()) > 1.5)
    std::printf("warning:   the machine is busy; every figure is a best-of, but ratios may move\n");
}

#if defined(__AVX512F__)
inline constexpr int kChains = 16;  // of 32 vector registers
inline constexpr int kLanes = 16;
inline constexpr const char* kPeakKernel = "AVX-512 vfmadd (16 zmm chains)";
using Packet = __m512;
inline Packet Set1(float x) { return _mm512_set1_ps(x); }
inline Packet Fma(Packet a, Packet b, Packet c) { return _mm512_fmadd_ps(a, b, c); }
inline float Sum(Packet a) {
  alignas(64) float v[16];
  _mm512_store_ps(v, a);
  return std::accumulate(v, v + 16, 0.0f);
}
#elif defined(__AVX2__) && defined(__FMA__)
inline constexpr int kChains = 12;  // of 16 vector registers: more would spill
inline constexpr int kLanes = 8;
inline constexpr const char* kPeakKernel = "AVX2 vfmadd (12 ymm chains)";
using Packet = __m256;
inline Packet Set1(float x) { return _mm256_set1_ps(x); }
inline Packet Fma(Packet a, Packet b, Packet c) { return _mm256_fmadd_ps(a, b, c); }
inline float Sum(Packet a) {
  alignas(32) float v[8];
  _mm256_store_ps(v, a);
  return std::accumulate(v, v + 8, 0.0f);
}
#else
inline constexpr int kChains = 12;
inline constexpr int kLanes = 1;
inline constexpr const char* kPeakKernel = "scalar fma (no AVX2/AVX-512 at compile time)";
using Packet = float;
inline Packet Set1(float x) { return x; }
inline Packet Fma(Packet a, Packet b, Packet c) { return std::fma(a, b, c); }
inline float Sum(Packet a) { return a; }
#endif

// kChains independent accumulators, each acc = acc * a + b: enough chains to cover the FMA
// latency on both pipes, nothing touching memory.
__attribute__((noinline)) inline float FmaChains(int64_t iterations, float seed) {
  Packet acc[kChains];
  for (int c = 0; c < kChains; ++c) acc[c] = Set1(seed + 0.001f * c);
  const Packet a = Set1(0.9999999f), b = Set1(1e-7f);
  for (int64_t i = 0; i < iterations; ++i) {
#pragma GCC unroll 16
    for (int c = 0; c < kChains; ++c) acc[c] = Fma(acc[c], a, b);
  }
  float total = 0;
  for (int c = 0; c < kChains; ++c) total += Sum(acc[c]);
  return total;
}

// One core's FMA peak in GFLOP/s, the best of `runs` short runs: the best is a run no other
// process interrupted.
inline double MeasurePeak(int runs) {
  const int64_t iterations = 1'000'000;  // about 2.5 ms at 200 GFLOP/s
  volatile float sink = 0;
  double best = 1e30;
  for (int r = 0; r < runs; ++r) {
    const auto a = Clock::now();
    sink = sink + FmaChains(iterations, 1.0f + r);
    best = std::min(best, Seconds(a, Clock::now()));
  }
  return 2.0 * kLanes * kChains * static_cast<double>(iterations) / best * 1e-9;
}

}  // namespace swarm::bench
