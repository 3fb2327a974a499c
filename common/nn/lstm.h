// A single-layer LSTM (Hochreiter & Schmidhuber 1997, with forget gate) over a batch of
// sequences, trained with truncated back-propagation through time.
#pragma once

#include "common/nn/parameters.h"
#include "common/nn/tensor.h"
#include "common/rng.h"

namespace swarm::nn {

class Lstm {
 public:
  // Gate rows are stacked [input; forget; cell; output] (PyTorch's order), each hidden rows.
  // Each gate's block of wx and wh is orthogonal (gain 1); the bias is 0 except the forget
  // gate's, which is 1 so that memory is kept at the start of training.
  Lstm(int in, int hidden, Rng* rng);

  Tensor wx;    // 4*hidden x in
  Tensor wh;    // 4*hidden x hidden
  Tensor bias;  // 4*hidden x 1

  // xs: in x (steps*B), time-major (columns [t*B, (t+1)*B) are step t); h0, c0: hidden x B.
  // Writes hs: hidden x (steps*B), h_t in step t's columns. Caches what Backward needs.
  // `keep`, when given, is 1 x (steps*B) of 0 or 1: a 0 in step t's column b starts a new
  // episode there, the state entering step t (h_{t-1}, c_{t-1}, or h0, c0) taken as zero.
  void Forward(const Matrix& xs, int steps, const Matrix& h0, const Matrix& c0, Matrix* hs,
               const Matrix* keep = nullptr);
  // For the last Forward and dL/dhs: adds the parameter gradients and writes dL/dxs unless
  // dxs is nullptr. The sequence is the truncation window: nothing flows into h0 or c0, nor
  // back across a reset.
  void Backward(const Matrix& dhs, Matrix* dxs = nullptr);
  // After Forward: the hidden state that entered each step (hidden x steps*B, resets
  // applied), i.e. h_{t-1} in step t's columns and h0 in step 0's.
  const Matrix& entering_hidden() const { return h_prev_; }
  // After Forward: the cell state after each column's step (hidden x steps*B), c_t in step
  // t's columns; with the hs of Forward, the state a further step would start from.
  const Matrix& cell() const { return c_; }
  // One inference step for x of in x B: h and c (hidden x B) are updated in place. No heap
  // allocation while the batch size stays the same.
  void Step(const Matrix& x, Matrix* h, Matrix* c);

  void Register(ParameterSet* params);
  int in() const { return static_cast<int>(wx.value.cols()); }
  int hidden() const { return static_cast<int>(wh.value.cols()); }

 private:
  // gates (4H x B, pre-activation) -> activated gates; c updated, h = o * tanh(c).
  void Cell(Eigen::Ref<Matrix> gates, const Eigen::Ref<const Matrix>& c_prev, Eigen::Ref<Matrix> c,
            Eigen::Ref<Matrix> tanh_c, Eigen::Ref<Matrix> h) const;

  int steps_ = 0;
  Eigen::Index batch_ = 0;
  // Forward's cache, reused from call to call.
  Matrix xs_;      // in x TB
  Matrix h_prev_;  // hidden x TB: h_{t-1} in step t's columns (h0 for t = 0), reset applied
  Matrix c_prev_;  // hidden x TB: the same for the cell state
  Matrix keep_;    // 1 x TB: the reset mask (all ones without one)
  Matrix gates_;   // 4H x TB, after their nonlinearities
  Matrix c_;       // hidden x TB
  Matrix tanh_c_;  // hidden x TB
  // Backward's buffers.
  Matrix dgates_;  // 4H x TB, pre-activation
  Matrix dh_;      // hidden x B
  Matrix dc_;      // hidden x B
  // Step's buffers.
  Matrix step_gates_;  // 4H x B
  Matrix step_tanh_c_;
};

}  // namespace swarm::nn
