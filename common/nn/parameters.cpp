#include "common/nn/parameters.h"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace swarm::nn {
namespace {

void CheckSize(size_t got, int64_t want, const char* what) {
  if (static_cast<int64_t>(got) != want)
    throw std::invalid_argument(std::string("ParameterSet::") + what + ": span of " +
                                std::to_string(got) + " floats, parameters have " +
                                std::to_string(want));
}

}  // namespace

void ParameterSet::Add(Tensor* tensor) {
  if (tensor->grad.rows() != tensor->value.rows() || tensor->grad.cols() != tensor->value.cols())
    tensor->grad = Matrix::Zero(tensor->value.rows(), tensor->value.cols());
  tensors_.push_back(tensor);
  size_ += tensor->value.size();
}

void ParameterSet::ZeroGrad() {
  for (Tensor* t : tensors_) t->grad.setZero();
}

void ParameterSet::Flatten(std::span<float> out) const {
  CheckSize(out.size(), size_, "Flatten");
  float* p = out.data();
  for (const Tensor* t : tensors_) {
    if (t->value.size() > 0) std::memcpy(p, t->value.data(), sizeof(float) * t->value.size());
    p += t->value.size();
  }
}

void ParameterSet::Unflatten(std::span<const float> in) {
  CheckSize(in.size(), size_, "Unflatten");
  const float* p = in.data();
  for (Tensor* t : tensors_) {
    if (t->value.size() > 0) std::memcpy(t->value.data(), p, sizeof(float) * t->value.size());
    p += t->value.size();
  }
}

void ParameterSet::FlattenGrad(std::span<float> out) const {
  CheckSize(out.size(), size_, "FlattenGrad");
  float* p = out.data();
  for (const Tensor* t : tensors_) {
    if (t->grad.size() > 0) std::memcpy(p, t->grad.data(), sizeof(float) * t->grad.size());
    p += t->grad.size();
  }
}

float ParameterSet::GradNorm() const {
  double sum = 0;
  for (const Tensor* t : tensors_) sum += t->grad.cast<double>().squaredNorm();
  return static_cast<float>(std::sqrt(sum));
}

float ParameterSet::ClipGradNorm(float max_norm) {
  const float norm = GradNorm();
  if (std::isfinite(norm) && norm > max_norm) {
    const float scale = max_norm / (norm + 1e-6f);
    for (Tensor* t : tensors_) t->grad *= scale;
  }
  return norm;
}

bool ParameterSet::GradFinite() const {
  for (const Tensor* t : tensors_)
    if (!t->grad.allFinite()) return false;
  return true;
}

}  // namespace swarm::nn
