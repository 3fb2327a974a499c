#include "common/nn/lstm.h"

#include <stdexcept>

#include "common/nn/dense.h"
#include "common/nn/gemm.h"
#include "common/nn/init.h"

namespace swarm::nn {

Lstm::Lstm(int in, int hidden, Rng* rng)
    : wx(ZeroTensor(4 * hidden, in)),
      wh(ZeroTensor(4 * hidden, hidden)),
      bias(ZeroTensor(4 * hidden, 1)) {
  if (in <= 0 || hidden <= 0) throw std::invalid_argument("Lstm: in and hidden must be positive");
  for (int gate = 0; gate < 4; ++gate) {
    Matrix block(hidden, in);
    OrthogonalInit(1.0f, rng, &block);
    wx.value.middleRows(gate * hidden, hidden) = block;
    block.resize(hidden, hidden);
    OrthogonalInit(1.0f, rng, &block);
    wh.value.middleRows(gate * hidden, hidden) = block;
  }
  bias.value.middleRows(hidden, hidden).setOnes();
}

void Lstm::Cell(Eigen::Ref<Matrix> gates, const Eigen::Ref<const Matrix>& c_prev,
                Eigen::Ref<Matrix> c, Eigen::Ref<Matrix> tanh_c, Eigen::Ref<Matrix> h) const {
  const Eigen::Index n = hidden();
  auto i = gates.middleRows(0, n).array();
  auto f = gates.middleRows(n, n).array();
  auto g = gates.middleRows(2 * n, n).array();
  auto o = gates.middleRows(3 * n, n).array();
  i = i.logistic();
  f = f.logistic();
  g = g.tanh();
  o = o.logistic();
  c.array() = f * c_prev.array() + i * g;
  tanh_c.array() = c.array().tanh();
  h.array() = o * tanh_c.array();
}

void Lstm::Forward(const Matrix& xs, int steps, const Matrix& h0, const Matrix& c0, Matrix* hs,
                   const Matrix* keep) {
  const Eigen::Index n = hidden();
  if (steps <= 0 || xs.cols() % steps != 0)
    throw std::invalid_argument("Lstm::Forward: xs columns must be steps * batch");
  if (keep != nullptr && (keep->rows() != 1 || keep->cols() != xs.cols()))
    throw std::invalid_argument("Lstm::Forward: keep must be 1 x steps * batch");
  const Eigen::Index batch = xs.cols() / steps;
  steps_ = steps;
  batch_ = batch;
  EnsureShape(xs.rows(), xs.cols(), &xs_);
  xs_ = xs;
  EnsureShape(1, xs.cols(), &keep_);
  if (keep != nullptr) {
    keep_ = *keep;
  } else {
    keep_.setOnes();
  }
  EnsureShape(n, xs.cols(), &h_prev_);
  EnsureShape(n, xs.cols(), &c_prev_);
  EnsureShape(4 * n, xs.cols(), &gates_);
  EnsureShape(n, xs.cols(), &c_);
  EnsureShape(n, xs.cols(), &tanh_c_);
  EnsureShape(n, xs.cols(), hs);
  // The input half of every step's gates in one product.
  GemmBias(wx.value, xs, bias.value.col(0), gates_);
  for (int t = 0; t < steps; ++t) {
    const Eigen::Index col = t * batch;
    const auto mask = keep_.row(0).segment(col, batch).array();
    auto h_prev = h_prev_.middleCols(col, batch);
    auto c_prev = c_prev_.middleCols(col, batch);
    if (t == 0) {
      h_prev = h0;
      c_prev = c0;
    } else {
      h_prev = hs->middleCols(col - batch, batch);
      c_prev = c_.middleCols(col - batch, batch);
    }
    h_prev.array().rowwise() *= mask;
    c_prev.array().rowwise() *= mask;
    auto gates_t = gates_.middleCols(col, batch);
    Gemm(wh.value, false, h_prev, false, /*accumulate=*/true, gates_t);
    Cell(gates_t, c_prev, c_.middleCols(col, batch), tanh_c_.middleCols(col, batch),
         hs->middleCols(col, batch));
  }
}

void Lstm::Backward(const Matrix& dhs, Matrix* dxs) {
  const Eigen::Index n = hidden(), batch = batch_;
  const Eigen::Index total = steps_ * batch;
  EnsureShape(4 * n, total, &dgates_);
  EnsureShape(n, batch, &dh_);
  EnsureShape(n, batch, &dc_);
  dc_.setZero();
  dh_.setZero();
  for (int t = steps_; t-- > 0;) {
    const Eigen::Index col = t * batch;
    // dh_ and dc_ hold what flows back from the step after (nothing after the last step).
    dh_ += dhs.middleCols(col, batch);
    const auto gates = gates_.middleCols(col, batch);
    const auto i = gates.middleRows(0, n).array();
    const auto f = gates.middleRows(n, n).array();
    const auto g = gates.middleRows(2 * n, n).array();
    const auto o = gates.middleRows(3 * n, n).array();
    const auto tanh_c = tanh_c_.middleCols(col, batch).array();
    const auto c_prev = c_prev_.middleCols(col, batch).array();
    auto dgates = dgates_.middleCols(col, batch);
    const auto dh = dh_.array();
    auto dc = dc_.array();
    dc += dh * o * (1.0f - tanh_c.square());
    dgates.middleRows(0, n).array() = dc * g * i * (1.0f - i);
    dgates.middleRows(n, n).array() = dc * c_prev * f * (1.0f - f);
    dgates.middleRows(2 * n, n).array() = dc * i * (1.0f - g.square());
    dgates.middleRows(3 * n, n).array() = dh * tanh_c * o * (1.0f - o);
    // Into step t - 1, unless the state was reset before step t.
    const auto mask = keep_.row(0).segment(col, batch).array();
    dc *= f;
    dc.rowwise() *= mask;
    if (t > 0) {
      Gemm(wh.value, true, dgates, false, /*accumulate=*/false, dh_);
      dh_.array().rowwise() *= mask;
    }
  }
  Gemm(dgates_, false, xs_, true, /*accumulate=*/true, wx.grad);
  Gemm(dgates_, false, h_prev_, true, /*accumulate=*/true, wh.grad);
  bias.grad.col(0) += dgates_.rowwise().sum();
  if (dxs != nullptr) {
    EnsureShape(in(), total, dxs);
    Gemm(wx.value, true, dgates_, false, /*accumulate=*/false, *dxs);
  }
}

void Lstm::Step(const Matrix& x, Matrix* h, Matrix* c) {
  const Eigen::Index n = hidden(), batch = x.cols();
  EnsureShape(4 * n, batch, &step_gates_);
  EnsureShape(n, batch, &step_tanh_c_);
  GemmBias(wx.value, x, bias.value.col(0), step_gates_);
  Gemm(wh.value, false, *h, false, /*accumulate=*/true, step_gates_);
  // c_t = f * c_{t-1} + i * g reads each element of c before writing it: in place is fine.
  Cell(step_gates_, *c, *c, step_tanh_c_, *h);
}

void Lstm::Register(ParameterSet* params) {
  params->Add(&wx);
  params->Add(&wh);
  params->Add(&bias);
}

}  // namespace swarm::nn
