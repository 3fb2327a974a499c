// The matrix types every network in swarm::nn works on, and a parameter with its gradient.
// Batches are column-major with one COLUMN per sample: rows are features, so a layer's
// y = W x + b is one GEMM over the whole batch.
#pragma once

#include <Eigen/Core>

namespace swarm::nn {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;
using Vector = Eigen::Matrix<float, Eigen::Dynamic, 1>;

// A trainable parameter. grad always has value's shape; Backward passes add into it.
struct Tensor {
  Matrix value;
  Matrix grad;
};

// A zero tensor (value and grad) of the given shape.
inline Tensor ZeroTensor(int rows, int cols) {
  return Tensor{Matrix::Zero(rows, cols), Matrix::Zero(rows, cols)};
}

// Resize *m to rows x cols, or *v to n, unless it already has that shape: buffers reused
// with the same batch size never touch the heap.
inline void EnsureShape(Eigen::Index rows, Eigen::Index cols, Matrix* m) {
  if (m->rows() != rows || m->cols() != cols) m->resize(rows, cols);
}
inline void EnsureSize(Eigen::Index n, Vector* v) {
  if (v->size() != n) v->resize(n);
}

}  // namespace swarm::nn
