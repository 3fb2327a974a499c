// A fully connected layer y = W x + b over a batch (one column per sample).
#pragma once

#include "common/nn/parameters.h"
#include "common/nn/tensor.h"
#include "common/rng.h"

namespace swarm::nn {

class Dense {
 public:
  // Orthogonal weights times gain (init.h), zero bias.
  Dense(int in, int out, Rng* rng, float gain = 1.0f);

  Tensor weight;  // out x in
  Tensor bias;    // out x 1

  // y = W x + b for x of in x B; *y is resized only when its shape differs.
  void Forward(const Matrix& x, Matrix* y) const;
  // For the x of a Forward and dL/dy: weight.grad += dy x^T, bias.grad += row sums of dy, and
  // *dx = W^T dy (resized only when its shape differs) unless dx is nullptr.
  void Backward(const Matrix& x, const Matrix& dy, Matrix* dx);

  void Register(ParameterSet* params);
  int in() const { return static_cast<int>(weight.value.cols()); }
  int out() const { return static_cast<int>(weight.value.rows()); }
};

}  // namespace swarm::nn
