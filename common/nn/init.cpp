#include "common/nn/init.h"

#include <Eigen/QR>
#include <algorithm>

namespace swarm::nn {

void OrthogonalInit(float gain, Rng* rng, Matrix* w) {
  const Eigen::Index rows = w->rows(), cols = w->cols();
  if (rows == 0 || cols == 0) return;
  const Eigen::Index tall = std::max(rows, cols), thin = std::min(rows, cols);
  Eigen::MatrixXd a(tall, thin);
  for (Eigen::Index j = 0; j < thin; ++j)
    for (Eigen::Index i = 0; i < tall; ++i) a(i, j) = rng->Normal();
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(tall, thin);
  const Eigen::MatrixXd& r = qr.matrixQR();
  for (Eigen::Index j = 0; j < thin; ++j)
    if (r(j, j) < 0) q.col(j) = -q.col(j);
  if (rows >= cols) {
    *w = (gain * q).cast<float>();
  } else {
    *w = (gain * q.transpose()).cast<float>();
  }
}

}  // namespace swarm::nn
