// SacTrainer's gradient steps allocate nothing: every batch matrix and workspace is sized
// once (STYLE.md: nothing allocated in the step loop).
#include "learner/sac_trainer.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>

#include "common/rng.h"

// Every malloc of this test binary, counted: operator new and Eigen both end here. glibc's
// own allocator stays underneath as __libc_malloc, so free() needs no counterpart.
extern "C" void* __libc_malloc(size_t size);
namespace {
std::atomic<long> mallocs{0};
}  // namespace
extern "C" void* malloc(size_t size) {
  mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}

namespace swarm {
namespace {

constexpr int kObs = 20, kAct = 3, kAgents = 8, kSteps = 32;

// A fragment of the right sizes; only the observations vary (the normaliser needs a spread).
Fragment Synthetic(uint64_t seed) {
  const size_t n = static_cast<size_t>(kSteps) * kAgents;
  Fragment f;
  f.steps = kSteps, f.agents = kAgents, f.obs_size = kObs, f.act_size = kAct;
  f.obs.resize((n + kAgents) * kObs);
  Rng rng(seed);
  for (float& x : f.obs) x = static_cast<float>(rng.Normal());
  f.actions.assign(n * kAct, 0.5f);
  f.logp.assign(n, -2.5f);
  f.rewards.assign(n, 1.0f);
  f.dones.assign(n, 0);
  return f;
}

// Mallocs during one Update after adding `fragments` fragments.
long MallocsOfUpdate(SacTrainer* t, int fragments, int64_t* steps) {
  for (int i = 0; i < fragments; ++i) t->Add(Synthetic(10 + i));
  const long before = mallocs.load();
  const UpdateStats s = t->Update(0.5);
  const long after = mallocs.load();
  *steps = s.samples / 64;
  return after - before;
}

TEST(SacTrainer, GradientStepsDoNotAllocate) {
  TrainConfig c;
  c.set_algorithm(SAC);
  c.mutable_network()->add_hidden(32);
  c.mutable_network()->add_hidden(32);
  c.mutable_network()->set_activation(RELU);
  c.set_batch_size(64);
  c.set_buffer_size(1000);
  c.mutable_sac()->set_steps_per_update(8);  // 32 gradient steps per fragment
  c.mutable_sac()->set_updates_per_step(1);
  SacTrainer t(c, kObs, kAct, 1);
  int64_t steps = 0;
  MallocsOfUpdate(&t, 1, &steps);  // warm-up: the networks size their buffers
  ASSERT_EQ(steps, 32);
  const long one = MallocsOfUpdate(&t, 1, &steps);
  ASSERT_EQ(steps, 32);
  const long three = MallocsOfUpdate(&t, 3, &steps);
  ASSERT_EQ(steps, 96);
  // Update itself may allocate (the normaliser's copy for the policy), the steps may not.
  EXPECT_EQ(one, three) << "mallocs per Update grow with its gradient steps";
  EXPECT_LT(one, 32) << "fewer than one malloc per gradient step";
}

}  // namespace
}  // namespace swarm
