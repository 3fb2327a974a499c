#include "common/nn/dense.h"

#include <algorithm>
#include <stdexcept>

#include "common/nn/gemm.h"
#include "common/nn/init.h"

namespace swarm::nn {
namespace {

// Columns per dW = dy x^T product; 0: the whole batch in one product. Gemm does not fall
// off FACTS.md's cliff either way, and bench/nn_bench measures both equally fast
// (docs/benchmarks.md), so the batch is not split.
constexpr Eigen::Index kWeightGradChunk = 0;

}  // namespace

Dense::Dense(int in, int out, Rng* rng, float gain)
    : weight(ZeroTensor(out, in)), bias(ZeroTensor(out, 1)) {
  if (in <= 0 || out <= 0) throw std::invalid_argument("Dense: in and out must be positive");
  OrthogonalInit(gain, rng, &weight.value);
}

void Dense::Forward(const Matrix& x, Matrix* y) const {
  EnsureShape(out(), x.cols(), y);
  GemmBias(weight.value, x, bias.value.col(0), *y);
}

void Dense::Backward(const Matrix& x, const Matrix& dy, Matrix* dx) {
  const Eigen::Index batch = x.cols();
  const Eigen::Index chunk =
      kWeightGradChunk > 0 ? kWeightGradChunk : std::max<Eigen::Index>(batch, 1);
  for (Eigen::Index start = 0; start < batch; start += chunk) {
    const Eigen::Index n = std::min(chunk, batch - start);
    Gemm(dy.middleCols(start, n), false, x.middleCols(start, n), true, /*accumulate=*/true,
         weight.grad);
  }
  bias.grad.col(0) += dy.rowwise().sum();
  if (dx != nullptr) {
    EnsureShape(in(), batch, dx);
    Gemm(weight.value, true, dy, false, /*accumulate=*/false, *dx);
  }
}

void Dense::Register(ParameterSet* params) {
  params->Add(&weight);
  params->Add(&bias);
}

}  // namespace swarm::nn
