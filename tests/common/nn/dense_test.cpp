#include "common/nn/dense.h"

#include <gtest/gtest.h>

#include "tests/common/nn/gradcheck.h"

namespace swarm::nn {
namespace {

using testing::CheckGradient;
using testing::Dot;
using testing::RandomMatrix;

TEST(Dense, ForwardIsWxPlusB) {
  Rng rng(1);
  Dense layer(3, 2, &rng);
  layer.weight.value << 1, 2, 3, 4, 5, 6;
  layer.bias.value << 0.5f, -1;
  Matrix x(3, 2);
  x << 1, 0, 0, 1, 1, 2;  // columns (1,0,1) and (0,1,2)
  Matrix y;
  layer.Forward(x, &y);
  Matrix want(2, 2);
  want << 4.5f, 8.5f, 9, 16;
  EXPECT_EQ(y, want);
}

TEST(Dense, InitIsOrthogonalTimesGainWithZeroBias) {
  Rng rng(2);
  Dense layer(16, 8, &rng, 0.5f);
  EXPECT_EQ(layer.in(), 16);
  EXPECT_EQ(layer.out(), 8);
  const Matrix gram = layer.weight.value * layer.weight.value.transpose();
  EXPECT_LT((gram - 0.25f * Matrix::Identity(8, 8)).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_EQ(layer.bias.value, Matrix::Zero(8, 1));
  EXPECT_EQ(layer.weight.grad, Matrix::Zero(8, 16));
}

TEST(Dense, ForwardKeepsTheOutputBufferWhenTheShapeMatches) {
  Rng rng(3);
  Dense layer(4, 5, &rng);
  const Matrix x = RandomMatrix(4, 7, &rng);
  Matrix y(5, 7);
  const float* storage = y.data();
  layer.Forward(x, &y);
  EXPECT_EQ(y.data(), storage);
}

class DenseGradient : public ::testing::TestWithParam<int> {};

TEST_P(DenseGradient, MatchesFiniteDifferences) {
  const int batch = GetParam();
  Rng rng(4);
  Dense layer(6, 5, &rng, 1.3f);
  layer.bias.value = RandomMatrix(5, 1, &rng);
  Matrix x = RandomMatrix(6, batch, &rng);
  const Matrix w = RandomMatrix(5, batch, &rng);  // L = sum(w .* y)
  Matrix y, dx;
  layer.Backward(x, w, &dx);
  auto loss = [&] {
    layer.Forward(x, &y);
    return Dot(w, y);
  };
  EXPECT_TRUE(CheckGradient(loss, &layer.weight.value, layer.weight.grad));
  EXPECT_TRUE(CheckGradient(loss, &layer.bias.value, layer.bias.grad));
  EXPECT_TRUE(CheckGradient(loss, &x, dx));
}

INSTANTIATE_TEST_SUITE_P(Batches, DenseGradient, ::testing::Values(1, 3, 40));

TEST(Dense, GradCheckCatchesAWrongGradient) {
  Rng rng(5);
  Dense layer(4, 3, &rng);
  Matrix x = RandomMatrix(4, 6, &rng);
  const Matrix w = RandomMatrix(3, 6, &rng);
  Matrix y;
  layer.Backward(x, w, nullptr);
  Matrix wrong = layer.weight.grad * 1.05f;
  auto loss = [&] {
    layer.Forward(x, &y);
    return Dot(w, y);
  };
  EXPECT_FALSE(CheckGradient(loss, &layer.weight.value, wrong));
}

TEST(Dense, BackwardAccumulates) {
  Rng rng(6);
  Dense layer(4, 3, &rng);
  const Matrix x = RandomMatrix(4, 6, &rng), dy = RandomMatrix(3, 6, &rng);
  layer.Backward(x, dy, nullptr);
  const Matrix once_w = layer.weight.grad, once_b = layer.bias.grad;
  layer.Backward(x, dy, nullptr);
  EXPECT_LT((layer.weight.grad - 2 * once_w).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((layer.bias.grad - 2 * once_b).cwiseAbs().maxCoeff(), 1e-5);
}

// The batch size of PPO's minibatches, with power-of-two widths: FACTS.md's cliff.
TEST(Dense, WeightGradientAtBatch1024MatchesDouble) {
  Rng rng(7);
  Dense layer(128, 128, &rng);
  const Matrix x = RandomMatrix(128, 1024, &rng), dy = RandomMatrix(128, 1024, &rng);
  Matrix dx;
  layer.Backward(x, dy, &dx);
  const Eigen::MatrixXd want = dy.cast<double>() * x.cast<double>().transpose();
  EXPECT_LT((layer.weight.grad.cast<double>() - want).cwiseAbs().maxCoeff(), 2e-3);
  const Eigen::MatrixXd want_dx = layer.weight.value.cast<double>().transpose() * dy.cast<double>();
  EXPECT_LT((dx.cast<double>() - want_dx).cwiseAbs().maxCoeff(), 1e-3);
  const Eigen::VectorXd want_db = dy.cast<double>().rowwise().sum();
  EXPECT_LT((layer.bias.grad.cast<double>() - want_db).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Dense, RegisterAddsWeightThenBias) {
  Rng rng(8);
  Dense layer(3, 2, &rng);
  ParameterSet params;
  layer.Register(&params);
  ASSERT_EQ(params.tensors().size(), 2u);
  EXPECT_EQ(params.tensors()[0], &layer.weight);
  EXPECT_EQ(params.tensors()[1], &layer.bias);
  EXPECT_EQ(params.size(), 8);
}

}  // namespace
}  // namespace swarm::nn
