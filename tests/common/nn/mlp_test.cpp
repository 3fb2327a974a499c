#include "common/nn/mlp.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/common/nn/gradcheck.h"

namespace swarm::nn {
namespace {

using testing::CheckGradient;
using testing::Dot;
using testing::RandomMatrix;

class MlpGradient : public ::testing::TestWithParam<Activation> {};

TEST_P(MlpGradient, MatchesFiniteDifferencesForParametersAndInput) {
  Rng rng(11);
  Mlp net(5, {8, 7}, 3, GetParam(), &rng, 0.7f);
  for (Dense& layer : net.layers()) layer.bias.value = RandomMatrix(layer.out(), 1, &rng, 0.3);
  Matrix x = RandomMatrix(5, 6, &rng);
  const Matrix w = RandomMatrix(3, 6, &rng);
  net.Forward(x);
  Matrix dx;
  net.Backward(w, &dx);
  auto loss = [&] { return Dot(w, net.Forward(x)); };
  // ReLU's kinks: a smaller step so that no pre-activation crosses zero (seeded, so fixed).
  testing::GradCheckOptions options;
  if (GetParam() == Activation::kRelu) options.eps = 2e-4;
  for (Dense& layer : net.layers()) {
    EXPECT_TRUE(CheckGradient(loss, &layer.weight.value, layer.weight.grad, options));
    EXPECT_TRUE(CheckGradient(loss, &layer.bias.value, layer.bias.grad, options));
  }
  EXPECT_TRUE(CheckGradient(loss, &x, dx, options));
}

INSTANTIATE_TEST_SUITE_P(Activations, MlpGradient,
                         ::testing::Values(Activation::kTanh, Activation::kRelu,
                                           Activation::kIdentity));

TEST(Mlp, ForwardAppliesTheActivationToHiddenLayersOnly) {
  Rng rng(12);
  Mlp net(2, {3}, 2, Activation::kRelu, &rng);
  net.layers()[0].weight.value << 1, 0, -1, 0, 0, 1;
  net.layers()[0].bias.value << 0, 0, -5;
  net.layers()[1].weight.value << 1, 1, 1, -1, -1, -1;
  net.layers()[1].bias.value << 0, -10;
  Matrix x(2, 1);
  x << 2, 3;
  // hidden = relu(2, -2, -2) = (2, 0, 0); output = (2, -12): linear, negative allowed.
  const Matrix& y = net.Forward(x);
  EXPECT_FLOAT_EQ(y(0, 0), 2.0f);
  EXPECT_FLOAT_EQ(y(1, 0), -12.0f);
  EXPECT_EQ(net.in(), 2);
  EXPECT_EQ(net.out(), 2);
}

// A trunk (activate_output): the output goes through the activation too; gradients and
// Infer follow.
TEST(Mlp, ActivatedOutputLayerGradientAndInfer) {
  Rng rng(15);
  Mlp net(4, {6}, 5, Activation::kTanh, &rng, 1.5f, /*activate_output=*/true);
  for (Dense& layer : net.layers()) layer.bias.value = RandomMatrix(layer.out(), 1, &rng, 0.3);
  Matrix x = RandomMatrix(4, 3, &rng, 2.0);
  const Matrix y = net.Forward(x);
  Matrix h, z;
  net.layers()[0].Forward(x, &h);
  h = h.array().tanh().matrix();
  net.layers()[1].Forward(h, &z);
  EXPECT_LT((y - z.array().tanh().matrix()).cwiseAbs().maxCoeff(), 1e-6);
  Matrix inferred;
  net.Infer(x, &inferred);
  EXPECT_EQ(inferred, y);
  const Matrix w = RandomMatrix(5, 3, &rng);
  Matrix dx;
  net.Backward(w, &dx);
  auto loss = [&] { return Dot(w, net.Forward(x)); };
  for (Dense& layer : net.layers()) {
    EXPECT_TRUE(CheckGradient(loss, &layer.weight.value, layer.weight.grad));
    EXPECT_TRUE(CheckGradient(loss, &layer.bias.value, layer.bias.grad));
  }
  EXPECT_TRUE(CheckGradient(loss, &x, dx));
}

TEST(Mlp, InferEqualsForwardBitwise) {
  Rng rng(13);
  Mlp net(121, {64, 64}, 3, Activation::kTanh, &rng, 0.01f);
  for (int batch : {1, 23, 1024}) {
    const Matrix x = RandomMatrix(121, batch, &rng);
    Matrix y;
    net.Infer(x, &y);
    const Matrix& forward = net.Forward(x);
    EXPECT_EQ(y, forward) << "batch " << batch;
  }
}

TEST(Mlp, InferLeavesForwardsCacheAlone) {
  Rng rng(14);
  Mlp net(4, {6}, 2, Activation::kTanh, &rng);
  const Matrix x = RandomMatrix(4, 5, &rng), other = RandomMatrix(4, 9, &rng);
  const Matrix dy = RandomMatrix(2, 5, &rng);
  net.Forward(x);
  net.Backward(dy);
  ParameterSet params;
  net.Register(&params);
  std::vector<float> want(params.size()), got(params.size());
  params.FlattenGrad(want);
  params.ZeroGrad();
  net.Forward(x);
  Matrix y;
  net.Infer(other, &y);  // between Forward and Backward
  net.Backward(dy);
  params.FlattenGrad(got);
  EXPECT_EQ(want, got);
}

TEST(Mlp, HiddenLayersAreOrthogonalWithGainSqrt2) {
  Rng rng(15);
  Mlp net(10, {20}, 4, Activation::kTanh, &rng, 0.01f);
  const Matrix& w0 = net.layers()[0].weight.value;  // 20 x 10: orthonormal columns
  EXPECT_LT((w0.transpose() * w0 - 2.0f * Matrix::Identity(10, 10)).cwiseAbs().maxCoeff(), 1e-4);
  const Matrix& w1 = net.layers()[1].weight.value;  // 4 x 20: orthonormal rows
  EXPECT_LT((w1 * w1.transpose() - 1e-4f * Matrix::Identity(4, 4)).cwiseAbs().maxCoeff(), 1e-7);
}

TEST(Mlp, RegisterCoversEveryLayer) {
  Rng rng(16);
  Mlp net(121, {128, 128, 128}, 1, Activation::kTanh, &rng);
  ParameterSet params;
  net.Register(&params);
  EXPECT_EQ(params.tensors().size(), 8u);
  EXPECT_EQ(params.size(), 121 * 128 + 128 + 2 * (128 * 128 + 128) + 128 + 1);
}

}  // namespace
}  // namespace swarm::nn
