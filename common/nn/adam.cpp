#include "common/nn/adam.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace swarm::nn {
namespace {

constexpr int64_t kLow24 = int64_t{1} << 24;

}  // namespace

Adam::Adam(ParameterSet* params, float beta1, float beta2, float eps)
    : params_(params), beta1_(beta1), beta2_(beta2), eps_(eps) {
  for (const Tensor* t : params_->tensors()) {
    m_.push_back(Matrix::Zero(t->value.rows(), t->value.cols()));
    v_.push_back(Matrix::Zero(t->value.rows(), t->value.cols()));
  }
}

void Adam::Step(float lr) {
  ++steps_;
  const double t = static_cast<double>(steps_);
  const float step_size = static_cast<float>(lr / (1.0 - std::pow(double{beta1_}, t)));
  const float inv_sqrt_bc2 = static_cast<float>(1.0 / std::sqrt(1.0 - std::pow(double{beta2_}, t)));
  const std::vector<Tensor*>& tensors = params_->tensors();
  // A plain loop: IEEE sqrt (Eigen's packet sqrt is an approximation under its default fast
  // math) and no GCC 12 -Wmaybe-uninitialized false positive from its AVX-512 path.
  for (size_t k = 0; k < tensors.size(); ++k) {
    const float* g = tensors[k]->grad.data();
    float* value = tensors[k]->value.data();
    float* m = m_[k].data();
    float* v = v_[k].data();
    for (Eigen::Index i = 0, n = m_[k].size(); i < n; ++i) {
      m[i] = beta1_ * m[i] + (1.0f - beta1_) * g[i];
      v[i] = beta2_ * v[i] + (1.0f - beta2_) * g[i] * g[i];
      value[i] -= step_size * m[i] / (std::sqrt(v[i]) * inv_sqrt_bc2 + eps_);
    }
  }
}

std::optional<float> Adam::ClippedStep(std::initializer_list<float> losses, float max_norm,
                                       float lr) {
  std::optional<float> norm;
  const bool finite =
      std::all_of(losses.begin(), losses.end(), [](float l) { return std::isfinite(l); });
  if (finite && params_->GradFinite()) {
    norm = params_->ClipGradNorm(max_norm);
    Step(lr);
  }
  params_->ZeroGrad();
  return norm;
}

void Adam::FlattenState(std::span<float> out) const {
  if (static_cast<int64_t>(out.size()) != state_size())
    throw std::invalid_argument("Adam::FlattenState: span of " + std::to_string(out.size()) +
                                " floats, state has " + std::to_string(state_size()));
  float* p = out.data();
  for (const std::vector<Matrix>* moments : {&m_, &v_})
    for (const Matrix& x : *moments) {
      if (x.size() > 0) std::memcpy(p, x.data(), sizeof(float) * x.size());
      p += x.size();
    }
  p[0] = static_cast<float>(steps_ % kLow24);
  p[1] = static_cast<float>(steps_ / kLow24);
}

void Adam::UnflattenState(std::span<const float> in) {
  if (static_cast<int64_t>(in.size()) != state_size())
    throw std::invalid_argument("Adam::UnflattenState: span of " + std::to_string(in.size()) +
                                " floats, state has " + std::to_string(state_size()));
  const float* p = in.data();
  for (std::vector<Matrix>* moments : {&m_, &v_})
    for (Matrix& x : *moments) {
      if (x.size() > 0) std::memcpy(x.data(), p, sizeof(float) * x.size());
      p += x.size();
    }
  steps_ = static_cast<int64_t>(p[0]) + static_cast<int64_t>(p[1]) * kLow24;
}

}  // namespace swarm::nn
