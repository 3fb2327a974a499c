// SacTrainer: its gradient steps allocate nothing (every batch matrix and workspace is
// sized once; STYLE.md: nothing allocated in the step loop), and recurrent SAC's losses,
// replay sequences and resume are checked against finite differences and checkpoints.
#include "learner/sac_trainer.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <cstring>

#include "common/rng.h"
#include "learner/checkpoint.h"
#include "tests/common/nn/gradcheck.h"
#include "tests/sanitizers.h"

// Every malloc of this test binary, counted: operator new and Eigen both end here. glibc's
// own allocator stays underneath as __libc_malloc, so free() needs no counterpart. (Not
// under a sanitizer, whose runtime owns malloc: the counting tests skip there.)
namespace {
std::atomic<long> mallocs{0};
}  // namespace
#if !SWARM_SANITIZER_MALLOC
extern "C" void* __libc_malloc(size_t size);
extern "C" void* malloc(size_t size) {
  mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
#endif

namespace swarm {

// The trainer's stages, one by one, for the gradient checks.
class SacTrainerPeer {
 public:
  explicit SacTrainerPeer(SacTrainer* t) : t_(t) {}
  // A batch, the policy's pass over it, the targets and the policy step's noise.
  void Prepare(float alpha) {
    t_->SampleBatch();
    t_->UnrollPolicy();
    t_->Targets(alpha);
    t_->FillNoise(&t_->w_.eps);
  }
  const nn::Matrix& ForwardPolicy() {
    return t_->policy_.ForwardMean(t_->w_.obs, t_->unit_, &t_->w_.h0, &t_->w_.c0, &t_->w_.keep);
  }
  float CriticLoss() { return t_->CriticLoss(); }
  float PolicyLoss(const nn::Matrix& out, float alpha) { return t_->PolicyLoss(out, alpha); }
  void BackwardPolicy() { t_->policy_.BackwardMean(t_->w_.dpolicy); }
  GaussianPolicy& policy() { return t_->policy_; }
  nn::ParameterSet& policy_params() { return t_->policy_params_; }
  nn::ParameterSet& q_params() { return t_->q_params_; }
  const SacTrainer::Workspace& w() const { return t_->w_; }
  int sequences() const { return static_cast<int>(t_->w_.idx.size()); }
  const std::vector<float>& replay_obs() const { return t_->obs_; }
  const std::vector<float>& replay_state() const { return t_->state_; }
  const std::vector<float>& replay_keep() const { return t_->keep_; }

 private:
  SacTrainer* t_;
};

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
  if (SWARM_SANITIZER_MALLOC) GTEST_SKIP() << "malloc is the sanitizer's";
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

TEST(SacTrainer, UpdateReportsTheEntropyCoefficientAsAlpha) {
  TrainConfig c;
  c.set_algorithm(SAC);
  c.mutable_network()->add_hidden(16);
  c.set_batch_size(64);
  c.set_buffer_size(1000);
  c.mutable_sac()->set_steps_per_update(32);
  c.mutable_sac()->set_updates_per_step(1);
  SacTrainer t(c, kObs, kAct, 1);
  t.Add(Synthetic(3));
  const UpdateStats s = t.Update(0);
  ASSERT_GT(s.samples, 0);
  EXPECT_EQ(s.alpha, t.alpha());
  EXPECT_NE(s.alpha, c.sac().init_entropy_coef());  // after the update's steps
  EXPECT_EQ(s.approx_kl, 0.0f);                     // SAC measures no KL
  EXPECT_EQ(s.clip_fraction, 0.0f);
  EXPECT_EQ(s.rollback_fraction, 0.0f);
}

}  // namespace
}  // namespace swarm

namespace swarm {
namespace {

// Recurrent SAC at small sizes (configs/csac.pbtxt's shape): 2 dense layers, an LSTM,
// sequences of kSeq steps.
constexpr int kSeq = 4;
TrainConfig RecurrentConfig(int hidden, int lstm, int batch, int buffer) {
  TrainConfig c;
  c.set_algorithm(SAC);
  c.mutable_network()->add_hidden(hidden);
  c.mutable_network()->add_hidden(hidden);
  c.mutable_network()->set_activation(RELU);
  c.mutable_network()->set_lstm_size(lstm);
  c.mutable_network()->set_sequence_length(kSeq);
  c.set_batch_size(batch);
  c.set_buffer_size(buffer);
  c.mutable_sac()->set_steps_per_update(8);
  c.mutable_sac()->set_updates_per_step(1);
  return c;
}

// A recurrent fragment as an actor sends it: `steps` (a multiple of kSeq) of `agents`, an
// episode end per agent at a step inside a sequence, random actions and rewards, and a
// random state entering every sequence (what the actor stored).
Fragment RecurrentFragment(uint64_t seed, int obs, int act, int agents, int steps, int lstm) {
  const size_t n = static_cast<size_t>(steps) * agents;
  Fragment f;
  f.steps = steps, f.agents = agents, f.obs_size = obs, f.act_size = act;
  Rng rng(seed);
  auto fill = [&rng](std::vector<float>* v, size_t size, double scale) {
    v->resize(size);
    for (float& x : *v) x = static_cast<float>(scale * rng.Normal());
  };
  fill(&f.obs, (n + agents) * obs, 1.0);
  fill(&f.actions, n * act, 0.5);
  for (float& a : f.actions) a = std::tanh(a);
  f.logp.assign(n, -1.0f);
  fill(&f.rewards, n, 1.0);
  f.dones.assign(n, 0);
  for (int a = 0; a < agents; ++a)
    f.dones[static_cast<size_t>(1 + a % (steps - 1)) * agents + a] = 1;
  fill(&f.final_obs, static_cast<size_t>(agents) * obs, 1.0);
  fill(&f.initial_state, static_cast<size_t>(steps / kSeq) * agents * 2 * lstm, 0.5);
  return f;
}

// The state serialised as a checkpoint file holds it, and parsed back. (Not through
// ReadCheckpoint: these trainers have synthetic sizes, no scenario's, which a checkpoint file
// must have; checkpoint_test covers the file.)
CheckpointState Reserialised(const CheckpointState& st) {
  CheckpointState back;
  EXPECT_TRUE(back.ParseFromString(st.SerializeAsString()));
  return back;
}

std::vector<float> Grads(const nn::ParameterSet& p) {
  std::vector<float> g(p.size());
  p.FlattenGrad(g);
  return g;
}

// Finite differences over every parameter tensor of `p`, against the flattened gradient
// `analytic` (in p's order).
void ExpectGradient(const std::function<double()>& loss, nn::ParameterSet* p,
                    const std::vector<float>& analytic, const char* what) {
  size_t at = 0;
  for (nn::Tensor* t : p->tensors()) {
    EXPECT_TRUE(nn::testing::CheckGradient(loss, t->value.data(), t->value.size(), &analytic[at]))
        << what << ", tensor at " << at;
    at += t->value.size();
  }
}

// The critics' loss through their inputs [obs; action; the policy's hidden state], and the
// policy's loss through the squashed sample, the LSTM unrolled from the stored states (with
// a reset inside a sequence) and its trunk. The critics' state input is held at the
// policy's current pass: the loss as the trainer differentiates it, nothing into memory.
TEST(SacTrainer, RecurrentLossGradientsMatchFiniteDifferences) {
  constexpr int kO = 3, kA = 2, kLstm = 4;
  TrainConfig c = RecurrentConfig(5, kLstm, 3 * kSeq, 64);
  // Smooth: with ReLU and zero biases a sample whose first layer is all off sits exactly on
  // the kink of the next, where finite differences see half a slope.
  c.mutable_network()->set_activation(TANH);
  SacTrainer t(c, kO, kA, 3);
  t.Add(RecurrentFragment(4, kO, kA, 2, 2 * kSeq, kLstm));
  SacTrainerPeer peer(&t);
  const float alpha = 0.3f;
  peer.Prepare(alpha);
  ASSERT_EQ(peer.sequences(), 3);
  // Critics, on the stored actions.
  peer.q_params().ZeroGrad();
  peer.CriticLoss();
  const std::vector<float> dq = Grads(peer.q_params());
  ExpectGradient([&] { return double{peer.CriticLoss()}; }, &peer.q_params(), dq, "critic");
  peer.q_params().ZeroGrad();
  // Policy, through the LSTM.
  peer.policy_params().ZeroGrad();
  peer.PolicyLoss(peer.ForwardPolicy(), alpha);
  peer.BackwardPolicy();
  const std::vector<float> dp = Grads(peer.policy_params());
  auto policy_loss = [&] { return double{peer.PolicyLoss(peer.ForwardPolicy(), alpha)}; };
  ExpectGradient(policy_loss, &peer.policy_params(), dp, "policy");
  // The LSTM's recurrent weights get a gradient (the sequence is unrolled, not cut per step).
  double wh = 0;
  const size_t trunk = peer.policy_params().tensors()[0]->value.size() +
                       peer.policy_params().tensors()[1]->value.size() +
                       peer.policy_params().tensors()[2]->value.size() +
                       peer.policy_params().tensors()[3]->value.size();
  const size_t wx = static_cast<size_t>(4 * kLstm) * c.network().hidden(1);
  for (size_t i = trunk + wx; i < trunk + wx + 4 * kLstm * kLstm; ++i) wh += std::abs(dp[i]);
  EXPECT_GT(wh, 1e-4);
}

// The critics see the state entering each step, their targets the state after it; the
// targets' next action is the one the unrolled policy takes at the next step.
TEST(SacTrainer, RecurrentCriticsSeeThePolicysState) {
  constexpr int kO = 3, kA = 2, kLstm = 4;
  SacTrainer t(RecurrentConfig(6, kLstm, 4 * kSeq, 64), kO, kA, 5);
  t.Add(RecurrentFragment(6, kO, kA, 2, 2 * kSeq, kLstm));
  SacTrainerPeer peer(&t);
  peer.Prepare(0.5f);
  const auto& w = peer.w();
  const int s = peer.sequences(), rows = kO + kA;
  const nn::Matrix out = peer.ForwardPolicy();
  nn::Matrix next;
  peer.policy().NextStepMean(w.next_obs, &next);
  int continued = 0, resets = 0;
  for (int j = 0; j < s; ++j) {
    // The stored state enters the first step (it starts no episode).
    EXPECT_EQ(w.xa.col(j).tail(kLstm), w.h0.col(j)) << "sequence " << j;
    for (int tau = 0; tau + 1 < kSeq; ++tau) {
      const int col = tau * s + j, after = col + s;
      EXPECT_EQ(w.xn.col(col).tail(kLstm), peer.policy().lstm_output().col(col));
      if (w.keep(0, after) == 0) {  // the episode ended: the next step starts from zero
        EXPECT_EQ(w.xa.col(after).tail(kLstm), nn::Vector::Zero(kLstm));
        ++resets;
        continue;
      }
      EXPECT_EQ(w.xn.col(col).tail(kLstm), w.xa.col(after).tail(kLstm));
      ASSERT_EQ(w.next_obs.col(col), w.obs.col(after));
      EXPECT_LT((next.col(col) - out.col(after)).cwiseAbs().maxCoeff(), 1e-5);
      ++continued;
    }
  }
  EXPECT_GT(continued, 0);
  EXPECT_GT(resets, 0);
  EXPECT_EQ(w.xa.rows(), rows + kLstm);
}

// Sequences, reset masks and stored states survive a checkpoint bit for bit.
TEST(SacTrainer, RecurrentReplayRoundTripsThroughACheckpoint) {
  constexpr int kO = 4, kA = 3, kLstm = 5, kAgents = 3;
  TrainConfig c = RecurrentConfig(8, kLstm, 2 * kSeq, 40 * kSeq);
  c.mutable_sac()->set_save_replay_buffer(true);
  SacTrainer a(c, kO, kA, 1);
  const Fragment f = RecurrentFragment(8, kO, kA, kAgents, 3 * kSeq, kLstm);
  a.Add(f);
  EXPECT_EQ(a.replay_size(), 3 * kSeq * kAgents);
  SacTrainerPeer pa(&a);
  // Unit c * agents + a holds agent a's steps [c * kSeq, (c + 1) * kSeq) and its state.
  const int unit = 1 * kAgents + 2;
  for (int tau = 0; tau < kSeq; ++tau)
    for (int k = 0; k < kO; ++k)
      ASSERT_EQ(pa.replay_obs()[(unit * kSeq + tau) * kO + k],
                f.obs[((kSeq + tau) * kAgents + 2) * kO + k]);
  for (int k = 0; k < 2 * kLstm; ++k)
    ASSERT_EQ(pa.replay_state()[unit * 2 * kLstm + k], f.initial_state[unit * 2 * kLstm + k]);
  CheckpointState st;
  a.SaveState(&st);
  const CheckpointState back = Reserialised(st);
  SacTrainer b(c, kO, kA, 99);
  ASSERT_TRUE(b.LoadState(back));
  SacTrainerPeer pb(&b);
  EXPECT_EQ(b.replay_size(), a.replay_size());
  EXPECT_EQ(pb.replay_obs(), pa.replay_obs());
  EXPECT_EQ(pb.replay_state(), pa.replay_state());
  EXPECT_EQ(pb.replay_keep(), pa.replay_keep());
  CheckpointState again;
  b.SaveState(&again);
  EXPECT_EQ(again.replay_buffer(), st.replay_buffer());
  // A feed-forward trainer of the same sizes does not take it.
  TrainConfig ff = c;
  ff.mutable_network()->set_lstm_size(0);
  SacTrainer other(ff, kO, kA, 1);
  EXPECT_FALSE(other.LoadState(back));
}

// N updates, checkpoint, resume, one more update: the same weights as N + 1 uninterrupted.
TEST(SacTrainer, RecurrentResumeIsBitIdentical) {
  constexpr int kO = 6, kA = 3, kLstm = 8, kAgents = 4, n = 3;
  TrainConfig c = RecurrentConfig(16, kLstm, 4 * kSeq, 50 * kSeq);
  c.mutable_sac()->set_save_replay_buffer(true);
  c.mutable_sac()->set_steps_per_update(16);
  std::vector<Fragment> fragments;
  for (int i = 0; i <= n; ++i)
    fragments.push_back(RecurrentFragment(20 + i, kO, kA, kAgents, 4 * kSeq, kLstm));
  SacTrainer straight(c, kO, kA, 1), first(c, kO, kA, 1);
  for (int i = 0; i <= n; ++i) {
    straight.Add(fragments[i]);
    straight.Update(0.1 * i);
  }
  for (int i = 0; i < n; ++i) {
    first.Add(fragments[i]);
    first.Update(0.1 * i);
  }
  CheckpointState st;
  first.SaveState(&st);
  const CheckpointState back = Reserialised(st);
  SacTrainer resumed(c, kO, kA, 12345);  // another seed: everything must come back
  ASSERT_TRUE(resumed.LoadState(back));
  resumed.Add(fragments[n]);
  const UpdateStats s = resumed.Update(0.1 * n);
  EXPECT_GT(s.samples, 0);
  const std::vector<float> a = straight.Weights(), b = resumed.Weights();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(float)));
  EXPECT_NE(a, first.Weights());
  EXPECT_EQ(resumed.version(), n + 1);
}

}  // namespace
}  // namespace swarm

namespace swarm {
namespace {

TEST(SacTrainer, RecurrentGradientStepsDoNotAllocate) {
  if (SWARM_SANITIZER_MALLOC) GTEST_SKIP() << "malloc is the sanitizer's";
  TrainConfig c = RecurrentConfig(32, 16, 64, 1000);
  SacTrainer t(c, kObs, kAct, 1);
  auto update = [&](int fragments, int64_t* steps) {
    for (int i = 0; i < fragments; ++i)
      t.Add(RecurrentFragment(10 + i, kObs, kAct, kAgents, kSteps, 16));
    const long before = mallocs.load();
    *steps = t.Update(0.5).samples / 64;
    return mallocs.load() - before;
  };
  int64_t steps = 0;
  update(1, &steps);
  ASSERT_EQ(steps, 32);
  const long one = update(1, &steps);
  ASSERT_EQ(steps, 32);
  const long three = update(3, &steps);
  ASSERT_EQ(steps, 96);
  EXPECT_EQ(one, three) << "mallocs per Update grow with its gradient steps";
  EXPECT_LT(one, 32) << "fewer than one malloc per gradient step";
}

}  // namespace
}  // namespace swarm
