// The trainable tensors of one or more networks, as one list: what the optimiser steps, the
// gradient clip measures, and what flattens to the float vector of the wire and checkpoints.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "common/nn/tensor.h"

namespace swarm::nn {

// Non-owning: the tensors belong to the layers that Register them and must outlive this set.
class ParameterSet {
 public:
  void Add(Tensor* tensor);

  // Total number of floats over all tensors.
  int64_t size() const { return size_; }

  void ZeroGrad();

  // Values (or gradients) in Add order, each tensor column-major. The span must hold exactly
  // size() floats (std::invalid_argument otherwise). Flatten then Unflatten is bit-exact.
  void Flatten(std::span<float> out) const;
  void Unflatten(std::span<const float> in);
  void FlattenGrad(std::span<float> out) const;

  // Global L2 norm of all gradients (accumulated in double).
  float GradNorm() const;
  // Scales every gradient by max_norm / (norm + 1e-6) when the global norm exceeds max_norm,
  // so that afterwards it is at most max_norm; returns the norm before clipping. A non-finite
  // norm is returned and the gradients are left alone (check GradFinite()).
  float ClipGradNorm(float max_norm);
  bool GradFinite() const;

  const std::vector<Tensor*>& tensors() const { return tensors_; }

 private:
  std::vector<Tensor*> tensors_;
  int64_t size_ = 0;
};

}  // namespace swarm::nn
