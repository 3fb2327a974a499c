#include "common/nn/mlp.h"

#include <cmath>
#include <stdexcept>

namespace swarm::nn {

Mlp::Mlp(int in, std::vector<int> hidden, int out, Activation hidden_activation, Rng* rng,
         float output_gain, bool activate_output)
    : activation_(hidden_activation), activate_output_(activate_output) {
  int width = in;
  for (int h : hidden) {
    if (h <= 0) throw std::invalid_argument("Mlp: hidden widths must be positive");
    layers_.emplace_back(width, h, rng, std::sqrt(2.0f));
    width = h;
  }
  layers_.emplace_back(width, out, rng, output_gain);
  output_.resize(layers_.size());
  grad_.resize(layers_.size());
  infer_.resize(layers_.size() - 1);
}

void Mlp::Activate(Matrix* z) const {
  switch (activation_) {
    case Activation::kTanh:
      z->array() = z->array().tanh();
      break;
    case Activation::kRelu:
      z->array() = z->array().max(0.0f);
      break;
    case Activation::kIdentity:
      break;
  }
}

void Mlp::ActivationBackward(const Matrix& a, Matrix* grad) const {
  switch (activation_) {
    case Activation::kTanh:
      grad->array() *= 1.0f - a.array().square();
      break;
    case Activation::kRelu:
      grad->array() = (a.array() > 0.0f).select(grad->array(), 0.0f);
      break;
    case Activation::kIdentity:
      break;
  }
}

const Matrix& Mlp::Forward(const Matrix& x) {
  EnsureShape(x.rows(), x.cols(), &input_);
  input_ = x;
  const Matrix* layer_in = &input_;
  for (size_t l = 0; l < layers_.size(); ++l) {
    layers_[l].Forward(*layer_in, &output_[l]);
    if (Activated(l)) Activate(&output_[l]);
    layer_in = &output_[l];
  }
  return output_.back();
}

void Mlp::Backward(const Matrix& dy, Matrix* dx) {
  const Matrix* grad_out = &dy;
  if (activate_output_) {
    EnsureShape(dy.rows(), dy.cols(), &grad_.back());
    grad_.back() = dy;
    ActivationBackward(output_.back(), &grad_.back());
    grad_out = &grad_.back();
  }
  for (size_t l = layers_.size(); l-- > 0;) {
    const Matrix& layer_in = l == 0 ? input_ : output_[l - 1];
    Matrix* grad_in = l == 0 ? dx : &grad_[l - 1];
    layers_[l].Backward(layer_in, *grad_out, grad_in);
    if (l > 0) {
      ActivationBackward(output_[l - 1], grad_in);
      grad_out = grad_in;
    }
  }
}

void Mlp::Infer(const Matrix& x, Matrix* y) {
  const Matrix* layer_in = &x;
  for (size_t l = 0; l + 1 < layers_.size(); ++l) {
    layers_[l].Forward(*layer_in, &infer_[l]);
    Activate(&infer_[l]);
    layer_in = &infer_[l];
  }
  layers_.back().Forward(*layer_in, y);
  if (activate_output_) Activate(y);
}

void Mlp::Register(ParameterSet* params) {
  for (Dense& layer : layers_) layer.Register(params);
}

}  // namespace swarm::nn
