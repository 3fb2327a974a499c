// GaussianPolicy: what an actor computes step by step equals what the learner computes over
// a sequence, for feed-forward and recurrent policies, and the recurrent policy's gradients
// match finite differences.
#include "common/policy.h"

#include <gtest/gtest.h>

#include <vector>

#include "tests/common/nn/gradcheck.h"

namespace swarm {
namespace {

using nn::Matrix;
using nn::testing::CheckGradient;
using nn::testing::Dot;
using nn::testing::RandomMatrix;

Network Net(int lstm) {
  Network n;
  n.add_hidden(8);
  n.add_hidden(6);
  n.set_lstm_size(lstm);
  return n;
}

// Weights of scale 0.4 everywhere (the mean layer starts near zero otherwise).
void RandomiseWeights(GaussianPolicy* p, Rng* rng) {
  nn::ParameterSet params;
  p->Register(&params);
  std::vector<float> w(params.size());
  for (float& v : w) v = static_cast<float>(0.4 * rng->Normal());
  params.Unflatten(w);
}

// Deterministic actions are the mean.
Matrix ActMeans(GaussianPolicy* p, const Matrix& obs_cols) {
  const int rows = static_cast<int>(obs_cols.cols()), act = p->act_size();
  std::vector<float> obs(obs_cols.data(), obs_cols.data() + obs_cols.size());
  std::vector<float> actions(static_cast<size_t>(rows) * act), logp(rows);
  Rng rng(1);
  p->Act(obs, rows, &rng, true, actions, logp);
  return Eigen::Map<const Matrix>(actions.data(), act, rows);
}

TEST(GaussianPolicy, FeedForwardActEqualsForwardMean) {
  Rng rng(3);
  GaussianPolicy p(5, 2, Net(0), &rng);
  EXPECT_FALSE(p.recurrent());
  EXPECT_EQ(p.state_size(), 0);
  const Matrix x = RandomMatrix(5, 4, &rng);
  const Matrix acted = ActMeans(&p, x);
  const Matrix mean = p.ForwardMean(x);
  EXPECT_LT((acted - mean).cwiseAbs().maxCoeff(), 1e-6);
}

// Three rows stepped for six steps, row 1 starting a new episode at step 4: the actor's
// Act (with ResetRows) and the learner's ForwardMean (initial state + keep mask) agree, and
// CopyState at step 3 is the state entering step 3.
TEST(GaussianPolicy, RecurrentActStepByStepEqualsForwardMeanOverTheSequence) {
  Rng rng(4);
  const int obs = 5, act = 2, rows = 3, steps = 6, reset_at = 4, mem = 7;
  GaussianPolicy p(obs, act, Net(mem), &rng);
  ASSERT_TRUE(p.recurrent());
  EXPECT_EQ(p.state_size(), 2 * mem);
  RandomiseWeights(&p, &rng);  // so that the mean depends visibly on the state
  const Matrix xs = RandomMatrix(obs, steps * rows, &rng);
  p.ResetState(rows);
  Matrix acted(act, steps * rows);
  std::vector<float> state3(static_cast<size_t>(rows) * 2 * mem);
  for (int t = 0; t < steps; ++t) {
    if (t == reset_at) p.ResetRows(1, 1);
    if (t == 3) p.CopyState(state3);
    acted.middleCols(t * rows, rows) = ActMeans(&p, xs.middleCols(t * rows, rows));
  }
  Matrix h0 = Matrix::Zero(mem, rows), c0 = Matrix::Zero(mem, rows);
  Matrix keep = Matrix::Ones(1, steps * rows);
  keep(0, reset_at * rows + 1) = 0;
  const Matrix mean = p.ForwardMean(xs, steps, &h0, &c0, &keep);
  EXPECT_LT((acted - mean).cwiseAbs().maxCoeff(), 1e-5);
  // The state stored at step 3 is h_2, c_2: h matches the hidden state entering step 3.
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < mem; ++k)
      EXPECT_NEAR(state3[r * 2 * mem + k], p.memory()(k, 3 * rows + r), 1e-5);
  // Starting the sequence at step 3 from the stored state gives the same means.
  for (int r = 0; r < rows; ++r) {
    h0.col(r) = Eigen::Map<const nn::Vector>(&state3[r * 2 * mem], mem);
    c0.col(r) = Eigen::Map<const nn::Vector>(&state3[r * 2 * mem + mem], mem);
  }
  Matrix tail_keep = keep.rightCols((steps - 3) * rows);
  const Matrix tail =
      p.ForwardMean(xs.rightCols((steps - 3) * rows), steps - 3, &h0, &c0, &tail_keep);
  EXPECT_LT((tail - mean.rightCols((steps - 3) * rows)).cwiseAbs().maxCoeff(), 1e-5);
  // Memory matters: the same inputs from another state give other means.
  const Matrix zero = Matrix::Zero(mem, rows);
  const Matrix other =
      p.ForwardMean(xs.rightCols((steps - 3) * rows), steps - 3, &zero, &zero, &tail_keep);
  EXPECT_GT((other - tail).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(GaussianPolicy, RecurrentMeanGradientMatchesFiniteDifferences) {
  Rng rng(5);
  const int obs = 4, act = 2, seqs = 3, steps = 4, mem = 5;
  GaussianPolicy p(obs, act, Net(mem), &rng);
  RandomiseWeights(&p, &rng);
  nn::ParameterSet params;
  p.Register(&params);
  const Matrix x = RandomMatrix(obs, steps * seqs, &rng);
  const Matrix h0 = RandomMatrix(mem, seqs, &rng, 0.3), c0 = RandomMatrix(mem, seqs, &rng, 0.3);
  Matrix keep = Matrix::Ones(1, steps * seqs);
  keep(0, 2 * seqs) = 0;
  const Matrix dy = RandomMatrix(act, steps * seqs, &rng);
  params.ZeroGrad();
  p.ForwardMean(x, steps, &h0, &c0, &keep);
  p.BackwardMean(dy);
  std::vector<float> flat(params.size()), grad(params.size());
  params.Flatten(flat);
  params.FlattenGrad(grad);
  auto loss = [&] {
    params.Unflatten(flat);
    return Dot(dy, p.ForwardMean(x, steps, &h0, &c0, &keep));
  };
  // log_std (the last act_size entries) does not enter the mean.
  EXPECT_TRUE(
      CheckGradient(loss, flat.data(), static_cast<Eigen::Index>(flat.size()) - act, grad.data()));
}

TEST(GaussianPolicy, SnapshotRoundTripCarriesTheRecurrentWeights) {
  Rng rng(6), rng2(7);
  GaussianPolicy a(5, 2, Net(4), &rng), b(5, 2, Net(4), &rng2);
  PolicySnapshot s;
  nn::ParameterSet params;
  a.Register(&params);
  s.weights.resize(params.size());
  params.Flatten(s.weights);
  ASSERT_TRUE(b.Load(s));
  const Matrix x = RandomMatrix(5, 3, &rng);
  EXPECT_EQ(ActMeans(&a, x), ActMeans(&b, x));
  EXPECT_FALSE(GaussianPolicy(5, 2, Net(0), &rng).Load(s));  // other shape: refused
}

// CountWeights counts without building: the same count as the policy built, for PPO and SAC,
// feed-forward and recurrent, one layer and several.
TEST(GaussianPolicy, CountWeightsIsTheBuiltPolicysCount) {
  for (Algorithm algorithm : {PPO, SAC})
    for (int lstm : {0, 5})
      for (const std::vector<int>& hidden : {std::vector<int>{7}, std::vector<int>{6, 4, 3}}) {
        RunSpec spec;
        spec.obs_size = 11;
        spec.act_size = 3;
        spec.config.set_algorithm(algorithm);
        for (int w : hidden) spec.config.mutable_network()->add_hidden(w);
        spec.config.mutable_network()->set_lstm_size(lstm);
        Rng rng(1);
        const GaussianPolicy built(11, 3, spec.config.network(), &rng, algorithm == SAC);
        EXPECT_EQ(GaussianPolicy::CountWeights(spec), built.num_weights())
            << Algorithm_Name(algorithm) << " lstm " << lstm << " layers " << hidden.size();
      }
}

TEST(NormalizeObservation, ScalesClipsOrCopies) {
  const float raw[4] = {1, 3, -100, 100}, mean[4] = {1, 1, 0, 0}, inv_std[4] = {2, 2, 1, 1};
  float x[4];
  NormalizeObservation(raw, 4, mean, inv_std, x);
  EXPECT_EQ(x[0], 0.0f);
  EXPECT_EQ(x[1], 4.0f);
  EXPECT_EQ(x[2], -kObsClip);
  EXPECT_EQ(x[3], kObsClip);
  NormalizeObservation(raw, 4, nullptr, nullptr, x);
  EXPECT_EQ(std::vector<float>(x, x + 4), std::vector<float>(raw, raw + 4));
}

TEST(GaussianPolicy, NormalizeIntoAppliesTheNormaliserToEveryRow) {
  Rng rng(1);
  GaussianPolicy p(2, 1, Net(0), &rng);
  const std::vector<float> obs = {1, 2, 30, -40};
  p.SetNormalizer({0, 1}, {1, 0.5f});
  Matrix x;
  p.NormalizeInto(obs, 2, &x);
  EXPECT_EQ(x, (Matrix(2, 2) << 1, 10, 0.5f, -10).finished());
  p.SetNormalizer({}, {});
  p.NormalizeInto(obs, 2, &x);
  EXPECT_EQ(x, (Matrix(2, 2) << 1, 30, 2, -40).finished());
}

TEST(HiddenSizes, AreTheNetworksHiddenWidths) {
  EXPECT_EQ(HiddenSizes(Net(0)), (std::vector<int>{8, 6}));
  EXPECT_TRUE(HiddenSizes(Network()).empty());
}

}  // namespace
}  // namespace swarm
