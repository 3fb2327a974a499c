// After warm-up with a batch size, inference (Mlp::Infer, Lstm::Step) and the training step
// (Forward, Backward, clipping, Adam, the Gaussian heads) never touch the heap. Counted twice:
// global operator new (as tests/world/batch_test.cpp does) and malloc itself, which is what
// Eigen's aligned allocator calls. (Under AddressSanitizer or ThreadSanitizer only operator new is
// counted: their runtime owns malloc.)
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "common/nn/adam.h"
#include "common/nn/gaussian.h"
#include "common/nn/lstm.h"
#include "common/nn/mlp.h"
#include "tests/common/nn/gradcheck.h"
#include "tests/sanitizers.h"

namespace {
std::atomic<bool> counting{false};
std::atomic<long> news{0};
std::atomic<long> mallocs{0};
}  // namespace

void* operator new(std::size_t size) {
  if (counting.load(std::memory_order_relaxed)) news.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

#if !SWARM_SANITIZER_MALLOC
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* malloc(std::size_t size) {
  if (counting.load(std::memory_order_relaxed)) mallocs.fetch_add(1);
  return __libc_malloc(size);
}
#endif

namespace swarm::nn {
namespace {

using testing::RandomMatrix;

struct Count {
  long news, mallocs;
};

template <class F>
Count Allocations(F&& f) {
  news = 0;
  mallocs = 0;
  counting = true;
  f();
  counting = false;
  return Count{news.load(), mallocs.load()};
}

::testing::AssertionResult NoAllocation(const Count& c) {
  if (c.news == 0 && c.mallocs == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << c.news << " operator new, " << c.mallocs << " malloc";
}

TEST(NoAllocation, TheCounterSeesEigenAllocations) {
  // The test must be able to fail: a fresh Eigen matrix is one malloc (and no operator new).
  const Count c = Allocations([] {
    Matrix m(64, 64);
    m.setZero();
    EXPECT_EQ(m.sum(), 0.0f);
  });
#if !SWARM_SANITIZER_MALLOC
  EXPECT_GE(c.mallocs, 1);
#else
  (void)c;
#endif
  static int* volatile sink = nullptr;
  const Count n = Allocations([] { sink = new int(3); });
  delete sink;
  EXPECT_EQ(n.news, 1);
}

TEST(NoAllocation, MlpInferAfterWarmUp) {
  Rng rng(1);
  Mlp actor(121, {128, 128, 128}, 3, Activation::kTanh, &rng, 0.01f);
  for (int batch : {1, 23, 1024}) {
    const Matrix x = RandomMatrix(121, batch, &rng);
    Matrix y;
    actor.Infer(x, &y);  // warm-up
    EXPECT_TRUE(NoAllocation(Allocations([&] {
      for (int i = 0; i < 3; ++i) actor.Infer(x, &y);
    }))) << "batch "
         << batch;
  }
}

TEST(NoAllocation, LstmStepAfterWarmUp) {
  Rng rng(2);
  Lstm lstm(121, 64, &rng);
  for (int batch : {1, 23, 512}) {
    const Matrix x = RandomMatrix(121, batch, &rng);
    Matrix h = Matrix::Zero(64, batch), c = Matrix::Zero(64, batch);
    lstm.Step(x, &h, &c);  // warm-up
    EXPECT_TRUE(NoAllocation(Allocations([&] {
      for (int i = 0; i < 3; ++i) lstm.Step(x, &h, &c);
    }))) << "batch "
         << batch;
  }
}

TEST(NoAllocation, PpoLikeUpdateAfterWarmUp) {
  Rng rng(3);
  Mlp actor(121, {128, 128, 128}, 3, Activation::kTanh, &rng, 0.01f);
  Mlp critic(121, {128, 128, 128}, 1, Activation::kTanh, &rng);
  Tensor log_std = ZeroTensor(3, 1);
  ParameterSet params;
  actor.Register(&params);
  critic.Register(&params);
  params.Add(&log_std);
  Adam adam(&params);
  const Matrix x = RandomMatrix(121, 1024, &rng), action = RandomMatrix(3, 1024, &rng);
  const Matrix dv = RandomMatrix(1, 1024, &rng);
  const Vector dlogp = RandomMatrix(1024, 1, &rng);
  Vector logp, ls(3), dls(3);
  Matrix dmean;
  auto update = [&] {
    params.ZeroGrad();
    const Matrix& mean = actor.Forward(x);
    // A Vector, not log_std.value.col(0): a block passed as const Vector& is copied.
    ls = log_std.value.col(0);
    GaussianLogProb(mean, ls, action, &logp);
    dls.setZero();
    GaussianLogProbBackward(mean, ls, action, dlogp, &dmean, &dls);
    GaussianEntropyBackward(ls, -0.01f, &dls);
    log_std.grad.col(0) += dls;
    actor.Backward(dmean);
    critic.Forward(x);
    critic.Backward(dv);
    params.ClipGradNorm(0.5f);
    adam.Step(3e-4f);
  };
  update();  // warm-up
  EXPECT_TRUE(NoAllocation(Allocations([&] {
    for (int i = 0; i < 2; ++i) update();
  })));
}

TEST(NoAllocation, LstmTrainingStepAfterWarmUp) {
  Rng rng(4);
  Lstm lstm(16, 32, &rng);
  const Matrix xs = RandomMatrix(16, 8 * 64, &rng), dhs = RandomMatrix(32, 8 * 64, &rng);
  const Matrix h0 = Matrix::Zero(32, 64), c0 = Matrix::Zero(32, 64);
  Matrix hs, dxs;
  lstm.Forward(xs, 8, h0, c0, &hs);
  lstm.Backward(dhs, &dxs);
  EXPECT_TRUE(NoAllocation(Allocations([&] {
    lstm.Forward(xs, 8, h0, c0, &hs);
    lstm.Backward(dhs, &dxs);
  })));
}

TEST(NoAllocation, SquashedSampleAfterWarmUp) {
  Rng rng(5);
  const Matrix mean = RandomMatrix(3, 256, &rng), log_std = RandomMatrix(3, 256, &rng, 0.3);
  const Matrix noise = RandomMatrix(3, 256, &rng), da = RandomMatrix(3, 256, &rng);
  const Vector dlogp = RandomMatrix(256, 1, &rng);
  Matrix action, dmean, dls;
  Vector logp;
  SquashedSample(mean, log_std, noise, &action, &logp);
  SquashedSampleBackward(mean, log_std, noise, da, dlogp, &dmean, &dls);
  EXPECT_TRUE(NoAllocation(Allocations([&] {
    SquashedSample(mean, log_std, noise, &action, &logp);
    SquashedSampleBackward(mean, log_std, noise, da, dlogp, &dmean, &dls);
  })));
}

}  // namespace
}  // namespace swarm::nn
