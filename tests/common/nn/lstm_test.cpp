#include "common/nn/lstm.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/common/nn/gradcheck.h"

namespace swarm::nn {
namespace {

using testing::CheckGradient;
using testing::Dot;
using testing::RandomMatrix;

double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

TEST(Lstm, ForgetGateBiasStartsAtOne) {
  Rng rng(1);
  Lstm lstm(3, 4, &rng);
  EXPECT_EQ(lstm.in(), 3);
  EXPECT_EQ(lstm.hidden(), 4);
  Matrix want = Matrix::Zero(16, 1);
  want.middleRows(4, 4).setOnes();
  EXPECT_EQ(lstm.bias.value, want);
}

// One step of one unit by hand: c = f c0 + i g, h = o tanh(c).
TEST(Lstm, StepMatchesTheEquations) {
  Rng rng(2);
  Lstm lstm(1, 1, &rng);
  lstm.wx.value << 0.5f, -1.0f, 2.0f, 0.25f;  // i, f, g, o
  lstm.wh.value << 0.1f, 0.2f, -0.3f, 0.4f;
  lstm.bias.value << 0.0f, 1.0f, 0.5f, -0.5f;
  Matrix x(1, 1), h(1, 1), c(1, 1);
  x << 0.8f;
  h << -0.6f;
  c << 0.3f;
  const double i = Sigmoid(0.5 * 0.8 + 0.1 * -0.6);
  const double f = Sigmoid(-1.0 * 0.8 + 0.2 * -0.6 + 1.0);
  const double g = std::tanh(2.0 * 0.8 - 0.3 * -0.6 + 0.5);
  const double o = Sigmoid(0.25 * 0.8 + 0.4 * -0.6 - 0.5);
  const double c1 = f * 0.3 + i * g;
  lstm.Step(x, &h, &c);
  EXPECT_NEAR(c(0, 0), c1, 1e-6);
  EXPECT_NEAR(h(0, 0), o * std::tanh(c1), 1e-6);
}

TEST(Lstm, ForwardEqualsRepeatedSteps) {
  Rng rng(3);
  const int in = 5, hidden = 7, batch = 4, steps = 6;
  Lstm lstm(in, hidden, &rng);
  const Matrix xs = RandomMatrix(in, steps * batch, &rng);
  const Matrix h0 = RandomMatrix(hidden, batch, &rng, 0.5), c0 = RandomMatrix(hidden, batch, &rng);
  Matrix hs;
  lstm.Forward(xs, steps, h0, c0, &hs);
  ASSERT_EQ(hs.rows(), hidden);
  ASSERT_EQ(hs.cols(), steps * batch);
  Matrix h = h0, c = c0;
  for (int t = 0; t < steps; ++t) {
    lstm.Step(xs.middleCols(t * batch, batch), &h, &c);
    EXPECT_LT((hs.middleCols(t * batch, batch) - h).cwiseAbs().maxCoeff(), 1e-5) << "step " << t;
  }
}

TEST(Lstm, GradientMatchesFiniteDifferencesForParametersAndInputs) {
  Rng rng(4);
  const int in = 4, hidden = 5, batch = 3, steps = 4;
  Lstm lstm(in, hidden, &rng);
  lstm.bias.value += RandomMatrix(4 * hidden, 1, &rng, 0.3);
  Matrix xs = RandomMatrix(in, steps * batch, &rng);
  const Matrix h0 = RandomMatrix(hidden, batch, &rng, 0.5), c0 = RandomMatrix(hidden, batch, &rng);
  const Matrix w = RandomMatrix(hidden, steps * batch, &rng);  // L = sum(w .* hs)
  Matrix hs, dxs;
  lstm.Forward(xs, steps, h0, c0, &hs);
  lstm.Backward(w, &dxs);
  auto loss = [&] {
    lstm.Forward(xs, steps, h0, c0, &hs);
    return Dot(w, hs);
  };
  EXPECT_TRUE(CheckGradient(loss, &lstm.wx.value, lstm.wx.grad));
  EXPECT_TRUE(CheckGradient(loss, &lstm.wh.value, lstm.wh.grad));
  EXPECT_TRUE(CheckGradient(loss, &lstm.bias.value, lstm.bias.grad));
  EXPECT_TRUE(CheckGradient(loss, &xs, dxs));
}

TEST(Lstm, GradientOfTheLastStepOnlyReachesBackThroughTime) {
  Rng rng(5);
  const int in = 3, hidden = 4, batch = 2, steps = 5;
  Lstm lstm(in, hidden, &rng);
  Matrix xs = RandomMatrix(in, steps * batch, &rng);
  const Matrix h0 = Matrix::Zero(hidden, batch), c0 = Matrix::Zero(hidden, batch);
  Matrix w = Matrix::Zero(hidden, steps * batch);
  w.rightCols(batch) = RandomMatrix(hidden, batch, &rng);
  Matrix hs, dxs;
  lstm.Forward(xs, steps, h0, c0, &hs);
  lstm.Backward(w, &dxs);
  // The first step's inputs influence the last step's output only through the recurrence.
  EXPECT_GT(dxs.leftCols(batch).cwiseAbs().maxCoeff(), 1e-6);
  auto loss = [&] {
    lstm.Forward(xs, steps, h0, c0, &hs);
    return Dot(w, hs);
  };
  EXPECT_TRUE(CheckGradient(loss, &xs, dxs));
}

// A 0 in the reset mask starts that sequence afresh: the steps after it equal a Forward that
// begins there from a zero state, and no gradient crosses it.
TEST(Lstm, ResetMaskStartsASequenceAfreshAndStopsTheGradient) {
  Rng rng(7);
  const int in = 3, hidden = 4, batch = 2, steps = 6, reset_at = 3;
  Lstm lstm(in, hidden, &rng);
  lstm.bias.value += RandomMatrix(4 * hidden, 1, &rng, 0.3);
  Matrix xs = RandomMatrix(in, steps * batch, &rng);
  const Matrix h0 = RandomMatrix(hidden, batch, &rng, 0.5), c0 = RandomMatrix(hidden, batch, &rng);
  Matrix keep = Matrix::Ones(1, steps * batch);
  keep(0, reset_at * batch + 1) = 0;  // sequence 1 starts a new episode at step 3
  Matrix hs;
  lstm.Forward(xs, steps, h0, c0, &hs, &keep);
  // Sequence 1 from step 3 on equals a fresh run over its last three inputs.
  const int rest = steps - reset_at;
  Matrix tail(in, rest);
  for (int t = 0; t < rest; ++t) tail.col(t) = xs.col((reset_at + t) * batch + 1);
  Lstm copy = lstm;
  Matrix fresh;
  copy.Forward(tail, rest, Matrix::Zero(hidden, 1), Matrix::Zero(hidden, 1), &fresh);
  for (int t = 0; t < rest; ++t)
    EXPECT_LT((hs.col((reset_at + t) * batch + 1) - fresh.col(t)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(lstm.entering_hidden().col(reset_at * batch + 1), Matrix::Zero(hidden, 1));
  // Sequence 0 is untouched: it equals the run without a mask.
  Matrix unmasked;
  copy.Forward(xs, steps, h0, c0, &unmasked);
  for (int t = 0; t < steps; ++t)
    EXPECT_EQ(hs.col(t * batch), unmasked.col(t * batch)) << "step " << t;
  // Gradients, the mask included; sequence 1's early inputs get none from its late outputs.
  Matrix w = RandomMatrix(hidden, steps * batch, &rng);
  for (int t = 0; t < reset_at; ++t) w.col(t * batch + 1).setZero();
  Matrix dxs;
  lstm.Forward(xs, steps, h0, c0, &hs, &keep);
  lstm.Backward(w, &dxs);
  for (int t = 0; t < reset_at; ++t)
    EXPECT_EQ(dxs.col(t * batch + 1), Matrix::Zero(in, 1)) << "step " << t;
  auto loss = [&] {
    lstm.Forward(xs, steps, h0, c0, &hs, &keep);
    return Dot(w, hs);
  };
  EXPECT_TRUE(CheckGradient(loss, &lstm.wx.value, lstm.wx.grad));
  EXPECT_TRUE(CheckGradient(loss, &lstm.wh.value, lstm.wh.grad));
  EXPECT_TRUE(CheckGradient(loss, &lstm.bias.value, lstm.bias.grad));
  EXPECT_TRUE(CheckGradient(loss, &xs, dxs));
}

TEST(Lstm, BackwardAccumulatesAndRegisterAddsThreeTensors) {
  Rng rng(6);
  Lstm lstm(2, 3, &rng);
  const Matrix xs = RandomMatrix(2, 6, &rng), h0 = Matrix::Zero(3, 2), c0 = Matrix::Zero(3, 2);
  const Matrix dhs = RandomMatrix(3, 6, &rng);
  Matrix hs;
  lstm.Forward(xs, 3, h0, c0, &hs);
  lstm.Backward(dhs);
  const Matrix once = lstm.wh.grad;
  lstm.Backward(dhs);
  EXPECT_LT((lstm.wh.grad - 2 * once).cwiseAbs().maxCoeff(), 1e-5);
  ParameterSet params;
  lstm.Register(&params);
  EXPECT_EQ(params.size(), 12 * 2 + 12 * 3 + 12);
}

}  // namespace
}  // namespace swarm::nn
