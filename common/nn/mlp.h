// A multilayer perceptron: hidden Dense layers with one activation, a linear output layer.
// The policy and value networks of ppo/tppo/sac are Mlps.
#pragma once

#include <vector>

#include "common/nn/dense.h"
#include "common/nn/parameters.h"
#include "common/nn/tensor.h"
#include "common/rng.h"

namespace swarm::nn {

enum class Activation { kTanh, kRelu, kIdentity };

class Mlp {
 public:
  // Hidden layers get orthogonal weights with gain sqrt(2), the output layer output_gain
  // (0.01 for a policy mean, 1 for a value head, as in the PPO implementations). With
  // `activate_output` the output layer gets the hidden activation too (a trunk feeding an
  // LSTM).
  Mlp(int in, std::vector<int> hidden, int out, Activation hidden_activation, Rng* rng,
      float output_gain = 1.0f, bool activate_output = false);

  // Returns the out x B output for x of in x B and caches what Backward needs (including a
  // copy of x). The reference stays valid until the next Forward.
  const Matrix& Forward(const Matrix& x);
  // For the last Forward and dL/dy (out x B): adds the parameter gradients and writes
  // *dx = dL/dx unless dx is nullptr.
  void Backward(const Matrix& dy, Matrix* dx = nullptr);
  // The output without caching; Forward's cache is left alone. *y is resized only when its
  // shape differs.
  void Infer(const Matrix& x, Matrix* y);

  void Register(ParameterSet* params);
  int in() const { return layers_.front().in(); }
  int out() const { return layers_.back().out(); }
  const std::vector<Dense>& layers() const { return layers_; }
  std::vector<Dense>& layers() { return layers_; }

 private:
  void Activate(Matrix* z) const;
  // dz = da * f'(z), with f'(z) written in terms of a = f(z).
  void ActivationBackward(const Matrix& a, Matrix* grad) const;

  // Whether layer l's output goes through the activation.
  bool Activated(size_t l) const { return l + 1 < layers_.size() || activate_output_; }

  std::vector<Dense> layers_;
  Activation activation_;
  bool activate_output_;
  // Buffers reused from call to call: no allocation while the batch size stays the same.
  // None of them are shared between Forward/Backward and Infer.
  Matrix input_;                // Forward's x
  std::vector<Matrix> output_;  // output_[l]: layer l's output after its activation
  std::vector<Matrix> grad_;    // grad_[l]: dL/d(output_[l]) (pre-activation for the last)
  std::vector<Matrix> infer_;   // Infer's hidden outputs
};

}  // namespace swarm::nn
