// Adam (Kingma & Ba 2015) with bias correction, over every tensor of a ParameterSet.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <span>
#include <vector>

#include "common/nn/parameters.h"
#include "common/nn/tensor.h"

namespace swarm::nn {

class Adam {
 public:
  // params must not gain tensors afterwards and must outlive the optimiser.
  explicit Adam(ParameterSet* params, float beta1 = 0.9f, float beta2 = 0.999f, float eps = 1e-8f);

  // t += 1; m = b1 m + (1-b1) g; v = b2 v + (1-b2) g^2;
  // value -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps).
  void Step(float lr);
  // Clips the gradients to a global norm of max_norm (ParameterSet::ClipGradNorm) and steps,
  // unless a loss or a gradient is not finite: the weights are then kept. Zeroes the
  // gradients either way. Returns the norm before clipping, or nullopt when it skipped.
  std::optional<float> ClippedStep(std::initializer_list<float> losses, float max_norm, float lr);

  // m of every tensor (ParameterSet order), then v, then the step count as two floats
  // (low and high 24 bits, each an exact integer). Round trips are bit-exact.
  int64_t state_size() const { return 2 * params_->size() + 2; }
  void FlattenState(std::span<float> out) const;
  // std::invalid_argument when the span's size is not state_size().
  void UnflattenState(std::span<const float> in);

  int64_t steps() const { return steps_; }

 private:
  ParameterSet* params_;
  float beta1_, beta2_, eps_;
  int64_t steps_ = 0;
  std::vector<Matrix> m_, v_;
};

}  // namespace swarm::nn
