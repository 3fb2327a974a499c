// Gemm against a double-precision reference, for every transpose combination, accumulate or
// not, on whole matrices and column blocks, across the blocked, GEMV and tiny paths.
#include "common/nn/gemm.h"

#include <gtest/gtest.h>

#include <tuple>

#include "tests/common/nn/gradcheck.h"

namespace swarm::nn {
namespace {

using testing::RandomMatrix;

Eigen::MatrixXd Op(const Matrix& x, bool transpose) {
  return transpose ? Eigen::MatrixXd(x.cast<double>().transpose()) : x.cast<double>();
}

void ExpectProduct(int m, int n, int k, bool ta, bool tb, bool accumulate) {
  Rng rng(m * 1000003 + n * 1009 + k);
  const Matrix a = ta ? RandomMatrix(k, m, &rng) : RandomMatrix(m, k, &rng);
  const Matrix b = tb ? RandomMatrix(n, k, &rng) : RandomMatrix(k, n, &rng);
  Matrix c = RandomMatrix(m, n, &rng);
  Eigen::MatrixXd want = Op(a, ta) * Op(b, tb);
  if (accumulate) want += c.cast<double>();
  Gemm(a, ta, b, tb, accumulate, c);
  const double err = (c.cast<double>() - want).cwiseAbs().maxCoeff();
  EXPECT_LT(err, 1e-5 * (k + 1)) << m << "x" << n << "x" << k << " ta " << ta << " tb " << tb
                                 << " acc " << accumulate;
}

TEST(Gemm, MatchesReferenceForEveryShapeAndTranspose) {
  // Eigen's GEMV/tiny paths (one row or column, or m + n + k < 20), fewer than 16 rows
  // (Eigen's kernel), and our kernel's edges: 32-row tiles, 12-column tiles, depth passes
  // of 256, 256-row blocks and 264-column packed blocks.
  const std::tuple<int, int, int> shapes[] = {
      {1, 1, 1},      {3, 4, 5},      {1, 37, 64},   {64, 1, 121},   {128, 128, 1024},
      {3, 1024, 128}, {128, 1024, 3}, {5, 7, 0},     {16, 2, 1},     {17, 13, 9},
      {31, 12, 255},  {33, 11, 256},  {47, 25, 257}, {40, 265, 300}, {300, 30, 40},
      {257, 100, 33}, {32, 24, 512},  {15, 30, 30}};
  for (const auto& [m, n, k] : shapes)
    for (bool ta : {false, true})
      for (bool tb : {false, true})
        for (bool accumulate : {false, true}) ExpectProduct(m, n, k, ta, tb, accumulate);
}

TEST(GemmBias, IsProductPlusBiasInEveryColumn) {
  Rng rng(9);
  for (const auto& [m, n, k] :
       {std::tuple{128, 1024, 121}, std::tuple{3, 50, 64}, std::tuple{40, 1, 7},
        std::tuple{300, 13, 257}, std::tuple{20, 5, 0}}) {
    const Matrix a = RandomMatrix(m, k, &rng), b = RandomMatrix(k, n, &rng);
    const Vector bias = testing::RandomVector(m, &rng);
    Matrix c = RandomMatrix(m, n, &rng);  // overwritten
    GemmBias(a, b, bias, c);
    Eigen::MatrixXd want = a.cast<double>() * b.cast<double>();
    want.colwise() += bias.cast<double>();
    EXPECT_LT((c.cast<double>() - want).cwiseAbs().maxCoeff(), 1e-5 * (k + 1))
        << m << "x" << n << "x" << k;
  }
}

TEST(Gemm, OperandsWithAStrideLargerThanTheirRows) {
  Rng rng(10);
  const Matrix big_a = RandomMatrix(100, 70, &rng), b = RandomMatrix(70, 30, &rng);
  Matrix big_c = RandomMatrix(90, 30, &rng);
  const Matrix before = big_c;
  // Rows 10..59 of a (stride 100) into rows 20..69 of c (stride 90).
  Gemm(big_a.middleRows(10, 50), false, b, false, false, big_c.middleRows(20, 50));
  const Eigen::MatrixXd want = big_a.middleRows(10, 50).cast<double>() * b.cast<double>();
  EXPECT_LT((big_c.middleRows(20, 50).cast<double>() - want).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_EQ(big_c.topRows(20), before.topRows(20));
  EXPECT_EQ(big_c.bottomRows(20), before.bottomRows(20));
}

TEST(Gemm, WorksOnColumnBlocks) {
  Rng rng(3);
  const Matrix a = RandomMatrix(40, 300, &rng);
  const Matrix b = RandomMatrix(50, 300, &rng);
  Matrix c = Matrix::Zero(40, 50);
  // Sum of block products over the columns equals the whole product.
  for (int start = 0; start < 300; start += 128) {
    const int width = std::min(128, 300 - start);
    Gemm(a.middleCols(start, width), false, b.middleCols(start, width), true, true, c);
  }
  const Eigen::MatrixXd want = a.cast<double>() * b.cast<double>().transpose();
  EXPECT_LT((c.cast<double>() - want).cwiseAbs().maxCoeff(), 1e-3);
  // Writing into a column block leaves the other columns alone.
  Matrix out = Matrix::Constant(40, 20, 7.0f);
  const Matrix x = RandomMatrix(50, 5, &rng);
  Gemm(a.leftCols(50), false, x, false, false, out.middleCols(10, 5));
  const Eigen::MatrixXd want_block = a.leftCols(50).cast<double>() * x.cast<double>();
  EXPECT_LT((out.middleCols(10, 5).cast<double>() - want_block).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_EQ(out.leftCols(10), Matrix::Constant(40, 10, 7.0f));
  EXPECT_EQ(out.rightCols(5), Matrix::Constant(40, 5, 7.0f));
}

TEST(GemmDeathTest, ShapeMismatchAborts) {
  const Matrix a = Matrix::Ones(4, 3), b = Matrix::Ones(3, 5);
  Matrix wrong_rows(5, 5), wrong_depth = Matrix::Ones(2, 5);
  EXPECT_DEATH(Gemm(a, false, b, false, false, wrong_rows), "4x3 times 3x5 into 5x5");
  EXPECT_DEATH(Gemm(a, false, wrong_depth, false, false, wrong_rows), "Gemm");
  Matrix c(4, 5);
  EXPECT_DEATH(GemmBias(a, b, Vector::Zero(3), c), "bias of 3 for 4 rows");
}

}  // namespace
}  // namespace swarm::nn
