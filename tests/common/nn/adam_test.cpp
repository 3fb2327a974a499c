#include "common/nn/adam.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

#include "tests/common/nn/gradcheck.h"

namespace swarm::nn {
namespace {

using testing::RandomMatrix;

TEST(Adam, FirstStepIsLearningRateTimesSignOfTheGradient) {
  Tensor t = ZeroTensor(1, 6);
  t.grad << 1e-3f, -2.0f, 50.0f, -1e3f, 0.3f, -7e-2f;
  ParameterSet params;
  params.Add(&t);
  Adam adam(&params);
  adam.Step(0.01f);
  EXPECT_EQ(adam.steps(), 1);
  for (int i = 0; i < 6; ++i)
    EXPECT_NEAR(t.value(0, i), -0.01f * std::copysign(1.0f, t.grad(0, i)), 1e-6) << i;
}

// Minimises sum_i a_i (x_i - b_i)^2 with badly scaled curvatures.
TEST(Adam, ConvergesOnAQuadratic) {
  Rng rng(1);
  Tensor x = ZeroTensor(8, 1);
  const Vector a = RandomMatrix(8, 1, &rng).cwiseAbs().array() * 100 + 0.01f;
  const Vector b = RandomMatrix(8, 1, &rng);
  ParameterSet params;
  params.Add(&x);
  Adam adam(&params);
  for (int step = 0; step < 3000; ++step) {
    params.ZeroGrad();
    x.grad = 2 * a.cwiseProduct(x.value - b);
    adam.Step(step < 2000 ? 0.05f : 0.005f);
  }
  EXPECT_LT((x.value - b).cwiseAbs().maxCoeff(), 1e-2);
}

TEST(Adam, StateRoundTripIsBitExactAndResumesTheSameTrajectory) {
  Rng rng(2);
  Tensor w{RandomMatrix(3, 4, &rng), Matrix::Zero(3, 4)};
  Tensor b{RandomMatrix(3, 1, &rng), Matrix::Zero(3, 1)};
  ParameterSet params;
  params.Add(&w);
  params.Add(&b);
  Adam adam(&params, 0.8f, 0.99f, 1e-6f);
  auto set_grads = [&](int step) {
    Rng g(100 + step);
    w.grad = RandomMatrix(3, 4, &g);
    b.grad = RandomMatrix(3, 1, &g);
  };
  for (int step = 0; step < 5; ++step) {
    set_grads(step);
    adam.Step(1e-2f);
  }
  EXPECT_EQ(adam.state_size(), 2 * 15 + 2);
  std::vector<float> state(adam.state_size()), weights(params.size());
  adam.FlattenState(state);
  params.Flatten(weights);

  // A fresh optimiser on a copy of the weights, restored from the state.
  Tensor w2 = w, b2 = b;
  ParameterSet params2;
  params2.Add(&w2);
  params2.Add(&b2);
  Adam adam2(&params2, 0.8f, 0.99f, 1e-6f);
  adam2.UnflattenState(state);
  EXPECT_EQ(adam2.steps(), 5);
  std::vector<float> again(adam2.state_size());
  adam2.FlattenState(again);
  EXPECT_EQ(std::memcmp(state.data(), again.data(), sizeof(float) * state.size()), 0);

  for (int step = 5; step < 9; ++step) {
    set_grads(step);
    w2.grad = w.grad;
    b2.grad = b.grad;
    adam.Step(1e-2f);
    adam2.Step(1e-2f);
  }
  EXPECT_EQ(std::memcmp(w.value.data(), w2.value.data(), sizeof(float) * 12), 0);
  EXPECT_EQ(std::memcmp(b.value.data(), b2.value.data(), sizeof(float) * 3), 0);
}

TEST(Adam, LargeStepCountsSurviveTheRoundTrip) {
  Tensor t = ZeroTensor(1, 1);
  ParameterSet params;
  params.Add(&t);
  Adam adam(&params);
  std::vector<float> state(adam.state_size());
  adam.FlattenState(state);
  const int64_t steps = (int64_t{1} << 24) * 37 + 12345;  // beyond a float's exact integers
  state[2] = static_cast<float>(steps % (1 << 24));
  state[3] = 37.0f;
  adam.UnflattenState(state);
  EXPECT_EQ(adam.steps(), steps);
  std::vector<float> again(adam.state_size());
  adam.FlattenState(again);
  EXPECT_EQ(again, state);
}

TEST(Adam, WrongStateSizeThrows) {
  Tensor t = ZeroTensor(2, 2);
  ParameterSet params;
  params.Add(&t);
  Adam adam(&params);
  std::vector<float> state(adam.state_size() + 1);
  EXPECT_THROW(adam.FlattenState(state), std::invalid_argument);
  EXPECT_THROW(adam.UnflattenState(state), std::invalid_argument);
}

// The same gradients through ClippedStep and through ClipGradNorm then Step: identical
// weights, the norm before clipping returned, the gradients zeroed.
TEST(Adam, ClippedStepClipsToTheMaxNormThenSteps) {
  Rng rng(3);
  const Matrix grad = RandomMatrix(3, 4, &rng, 10);
  Tensor a = ZeroTensor(3, 4), b = ZeroTensor(3, 4);
  ParameterSet pa, pb;
  pa.Add(&a);
  pb.Add(&b);
  Adam adam_a(&pa), adam_b(&pb);
  a.grad = grad;
  b.grad = grad;
  const std::optional<float> norm = adam_a.ClippedStep({1.0f, 2.0f}, 0.5f, 0.01f);
  const float want = pb.ClipGradNorm(0.5f);
  adam_b.Step(0.01f);
  ASSERT_TRUE(norm.has_value());
  EXPECT_EQ(*norm, want);
  EXPECT_GT(*norm, 0.5f);
  EXPECT_EQ(0, std::memcmp(a.value.data(), b.value.data(), sizeof(float) * a.value.size()));
  EXPECT_EQ(a.grad, Matrix::Zero(3, 4));
  EXPECT_EQ(adam_a.steps(), 1);
}

TEST(Adam, ClippedStepSkipsNonFiniteLossesAndGradients) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  Tensor t = ZeroTensor(2, 2);
  ParameterSet params;
  params.Add(&t);
  Adam adam(&params);
  for (const float loss : {nan, inf, -inf}) {
    t.grad.setConstant(1);
    EXPECT_FALSE(adam.ClippedStep({0.5f, loss}, 1.0f, 0.01f).has_value()) << loss;
    EXPECT_EQ(t.grad, Matrix::Zero(2, 2));
  }
  t.grad.setConstant(1);
  t.grad(1, 0) = nan;
  EXPECT_FALSE(adam.ClippedStep({0.5f}, 1.0f, 0.01f).has_value());
  EXPECT_EQ(t.grad, Matrix::Zero(2, 2));
  EXPECT_EQ(t.value, Matrix::Zero(2, 2));  // the weights were kept
  EXPECT_EQ(adam.steps(), 0);
}

}  // namespace
}  // namespace swarm::nn
