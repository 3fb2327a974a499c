// The matrix products of the layers: c = op(a) * op(b), c += op(a) * op(b), or
// c = a * b + bias (the forward pass of a layer, bias added to every column).
//
// With AVX-512 (-march=native on the reference machine) the products with at least 16 rows
// run on our own register-blocked kernel: 32x12 tiles of c held in 24 zmm accumulators,
// packed panels of op(a), b read in place (or packed when transposed). On the layers' shapes
// at batch 1024 it reaches 85-95% of one core's FMA peak for y = W x and dx = W^T dy and
// 70-85% for dW = dy x^T, where Eigen 3.4's 48x4 kernel stays near 60% (bench/nn_bench,
// docs/benchmarks.md). Everything else (fewer rows, matrix-vector and tiny products, CPUs
// without AVX-512) goes to Eigen's kernel.
//
// Neither path allocates after warm-up: packing buffers are per thread and only grow.
// Eigen's own `c.noalias() += a * b` allocates them on every call once they exceed 128 KiB,
// and glibc returns that memory to the kernel after each call (heap trimming), so every
// product page-faults its buffers in again: that is FACTS.md's "power-of-two cliff" (dW =
// G X^T at batch 1024 runs 4x slower), not the sizes themselves. So the batch needs no
// chunking here. Thread-safe.
#pragma once

#include <Eigen/Core>

#include "common/nn/tensor.h"

namespace swarm::nn {

// Operands are column-major: a Matrix or a block of whole columns of one. (Anything else
// bound to the const references would be copied by Eigen.) c must have the shape
// op(a).rows() x op(b).cols() and must not alias a or b; a shape mismatch aborts.
void Gemm(const Eigen::Ref<const Matrix>& a, bool transpose_a, const Eigen::Ref<const Matrix>& b,
          bool transpose_b, bool accumulate, Eigen::Ref<Matrix> c);

// c = a * b + bias 1^T, in one sweep over c; bias has c.rows() entries.
void GemmBias(const Eigen::Ref<const Matrix>& a, const Eigen::Ref<const Matrix>& b,
              const Eigen::Ref<const Vector>& bias, Eigen::Ref<Matrix> c);

}  // namespace swarm::nn
