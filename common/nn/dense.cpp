#include "common/nn/dense.h"

#include <stdexcept>

#include "common/nn/gemm.h"
#include "common/nn/init.h"

namespace swarm::nn {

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
  // The whole batch in one product: Gemm has no batch-size cliff, and chunks of 256 columns
  // measured the same (docs/benchmarks.md).
  Gemm(dy, false, x, true, /*accumulate=*/true, weight.grad);
  bias.grad.col(0) += dy.rowwise().sum();
  if (dx != nullptr) {
    EnsureShape(in(), x.cols(), dx);
    Gemm(weight.value, true, dy, false, /*accumulate=*/false, *dx);
  }
}

void Dense::Register(ParameterSet* params) {
  params->Add(&weight);
  params->Add(&bias);
}

}  // namespace swarm::nn
