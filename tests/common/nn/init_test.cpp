#include "common/nn/init.h"

#include <gtest/gtest.h>

namespace swarm::nn {
namespace {

TEST(OrthogonalInit, RowsOrColumnsAreOrthonormalTimesGain) {
  Rng rng(1);
  for (auto [rows, cols] : {std::pair{64, 121}, std::pair{121, 64}, std::pair{32, 32}}) {
    Matrix w(rows, cols);
    OrthogonalInit(2.0f, &rng, &w);
    const Matrix gram = rows <= cols ? Matrix(w * w.transpose()) : Matrix(w.transpose() * w);
    const Matrix want = 4.0f * Matrix::Identity(gram.rows(), gram.cols());
    EXPECT_LT((gram - want).cwiseAbs().maxCoeff(), 1e-4) << rows << "x" << cols;
  }
}

TEST(OrthogonalInit, IsDeterministicPerSeed) {
  Matrix a(8, 5), b(8, 5), c(8, 5);
  Rng r1(7), r2(7), r3(8);
  OrthogonalInit(1.0f, &r1, &a);
  OrthogonalInit(1.0f, &r2, &b);
  OrthogonalInit(1.0f, &r3, &c);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

}  // namespace
}  // namespace swarm::nn
