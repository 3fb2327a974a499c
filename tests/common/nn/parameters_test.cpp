#include "common/nn/parameters.h"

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

struct TwoTensors {
  Tensor a = ZeroTensor(2, 3);
  Tensor b = ZeroTensor(4, 1);
  ParameterSet params;
  TwoTensors() {
    params.Add(&a);
    params.Add(&b);
  }
};

TEST(ParameterSet, SizeIsTotalFloats) {
  TwoTensors t;
  EXPECT_EQ(t.params.size(), 10);
  EXPECT_EQ(t.params.tensors().size(), 2u);
  EXPECT_EQ(t.params.tensors()[0], &t.a);
}

TEST(ParameterSet, FlattenIsAddOrderThenColumnMajor) {
  TwoTensors t;
  t.a.value << 1, 2, 3, 4, 5, 6;  // row-major comma init: (0,0)=1 (0,1)=2 ...
  t.b.value << 7, 8, 9, 10;
  std::vector<float> flat(10);
  t.params.Flatten(flat);
  EXPECT_EQ(flat, (std::vector<float>{1, 4, 2, 5, 3, 6, 7, 8, 9, 10}));
}

TEST(ParameterSet, FlattenUnflattenRoundTripIsBitExact) {
  TwoTensors t;
  Rng rng(5);
  t.a.value = RandomMatrix(2, 3, &rng, 1e3);
  t.b.value << -0.0f, std::numeric_limits<float>::denorm_min(),
      std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN();
  std::vector<float> flat(10), again(10);
  t.params.Flatten(flat);
  TwoTensors u;
  u.params.Unflatten(flat);
  u.params.Flatten(again);
  EXPECT_EQ(std::memcmp(flat.data(), again.data(), sizeof(float) * 10), 0);
  EXPECT_EQ(std::memcmp(t.a.value.data(), u.a.value.data(), sizeof(float) * 6), 0);
  EXPECT_TRUE(std::signbit(u.b.value(0)));
}

TEST(ParameterSet, WrongSpanSizeThrows) {
  TwoTensors t;
  std::vector<float> flat(9);
  EXPECT_THROW(t.params.Flatten(flat), std::invalid_argument);
  EXPECT_THROW(t.params.Unflatten(flat), std::invalid_argument);
  EXPECT_THROW(t.params.FlattenGrad(flat), std::invalid_argument);
}

TEST(ParameterSet, FlattenGradAndZeroGrad) {
  TwoTensors t;
  t.a.grad.setConstant(2);
  t.b.grad.setConstant(-1);
  std::vector<float> flat(10);
  t.params.FlattenGrad(flat);
  EXPECT_EQ(flat, (std::vector<float>{2, 2, 2, 2, 2, 2, -1, -1, -1, -1}));
  t.params.ZeroGrad();
  EXPECT_EQ(t.a.grad, Matrix::Zero(2, 3));
  EXPECT_EQ(t.b.grad, Matrix::Zero(4, 1));
}

TEST(ParameterSet, GradNormIsGlobalL2) {
  TwoTensors t;
  t.a.grad(0, 0) = 3;
  t.b.grad(3, 0) = 4;
  EXPECT_FLOAT_EQ(t.params.GradNorm(), 5.0f);
}

TEST(ParameterSet, ClipGradNormScalesOnlyAboveTheLimit) {
  TwoTensors t;
  t.a.grad(0, 0) = 3;
  t.b.grad(3, 0) = 4;
  EXPECT_FLOAT_EQ(t.params.ClipGradNorm(10.0f), 5.0f);  // below: untouched
  EXPECT_EQ(t.a.grad(0, 0), 3.0f);
  EXPECT_FLOAT_EQ(t.params.ClipGradNorm(1.0f), 5.0f);  // returns the norm before
  EXPECT_LE(t.params.GradNorm(), 1.0f);
  EXPECT_NEAR(t.params.GradNorm(), 1.0f, 1e-5);
  EXPECT_NEAR(t.a.grad(0, 0), 0.6f, 1e-5);  // direction kept
  EXPECT_NEAR(t.b.grad(3, 0), 0.8f, 1e-5);
  Rng rng(2);
  t.a.grad = RandomMatrix(2, 3, &rng, 100);
  t.b.grad = RandomMatrix(4, 1, &rng, 100);
  t.params.ClipGradNorm(0.5f);
  EXPECT_LE(t.params.GradNorm(), 0.5f);
}

TEST(ParameterSet, GradFinite) {
  TwoTensors t;
  EXPECT_TRUE(t.params.GradFinite());
  t.b.grad(2, 0) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(t.params.GradFinite());
  t.b.grad(2, 0) = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(t.params.GradFinite());
  const float norm = t.params.ClipGradNorm(1.0f);
  EXPECT_FALSE(std::isfinite(norm));
  EXPECT_TRUE(std::isinf(t.b.grad(2, 0)));  // left alone
}

TEST(ParameterSet, AddGivesAMissingGradItsShape) {
  Tensor t{Matrix::Ones(3, 2), Matrix()};
  ParameterSet params;
  params.Add(&t);
  EXPECT_EQ(t.grad, Matrix::Zero(3, 2));
}

}  // namespace
}  // namespace swarm::nn
