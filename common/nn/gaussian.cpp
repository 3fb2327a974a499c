#include "common/nn/gaussian.h"

#include <cmath>

namespace swarm::nn {
namespace {

constexpr float kHalfLog2Pi = 0.91893853320467274f;  // 0.5 * log(2 pi)
constexpr float kSquashEps = 1e-6f;

}  // namespace

void GaussianLogProb(const Matrix& mean, const Vector& log_std, const Matrix& action,
                     Vector* logp) {
  const Eigen::Index act = mean.rows(), batch = mean.cols();
  EnsureSize(batch, logp);
  const float norm = log_std.sum() + act * kHalfLog2Pi;
  for (Eigen::Index j = 0; j < batch; ++j) {
    float sq = 0;
    for (Eigen::Index i = 0; i < act; ++i) {
      const float z = (action(i, j) - mean(i, j)) * std::exp(-log_std(i));
      sq += z * z;
    }
    (*logp)(j) = -0.5f * sq - norm;
  }
}

void GaussianLogProbBackward(const Matrix& mean, const Vector& log_std, const Matrix& action,
                             const Vector& dlogp, Matrix* dmean, Vector* dlog_std) {
  const Eigen::Index act = mean.rows(), batch = mean.cols();
  EnsureShape(act, batch, dmean);
  for (Eigen::Index i = 0; i < act; ++i) {
    const float inv_std = std::exp(-log_std(i));
    float dls = 0;
    for (Eigen::Index j = 0; j < batch; ++j) {
      const float z = (action(i, j) - mean(i, j)) * inv_std;
      // d/dmean = z / std; d/dlog_std = z^2 - 1.
      (*dmean)(i, j) = dlogp(j) * z * inv_std;
      dls += dlogp(j) * (z * z - 1.0f);
    }
    (*dlog_std)(i) += dls;
  }
}

float GaussianEntropy(const Vector& log_std) {
  return log_std.sum() + log_std.size() * (0.5f + kHalfLog2Pi);
}

void GaussianEntropyBackward(const Vector& log_std, float dentropy, Vector* dlog_std) {
  dlog_std->head(log_std.size()).array() += dentropy;
}

void GaussianKl(const Matrix& mean_old, const Vector& log_std_old, const Matrix& mean_new,
                const Vector& log_std_new, Vector* kl) {
  const Eigen::Index act = mean_old.rows(), batch = mean_old.cols();
  EnsureSize(batch, kl);
  kl->setZero();
  for (Eigen::Index i = 0; i < act; ++i) {
    const float var_old = std::exp(2.0f * log_std_old(i));
    const float inv_2var_new = 0.5f * std::exp(-2.0f * log_std_new(i));
    const float log_ratio = log_std_new(i) - log_std_old(i);
    for (Eigen::Index j = 0; j < batch; ++j) {
      const float d = mean_old(i, j) - mean_new(i, j);
      (*kl)(j) += log_ratio + (var_old + d * d) * inv_2var_new - 0.5f;
    }
  }
}

void GaussianKlBackward(const Matrix& mean_old, const Vector& log_std_old, const Matrix& mean_new,
                        const Vector& log_std_new, const Vector& dkl, Matrix* dmean_new,
                        Vector* dlog_std_new) {
  const Eigen::Index act = mean_old.rows(), batch = mean_old.cols();
  EnsureShape(act, batch, dmean_new);
  for (Eigen::Index i = 0; i < act; ++i) {
    const float var_old = std::exp(2.0f * log_std_old(i));
    const float inv_var_new = std::exp(-2.0f * log_std_new(i));
    float dls = 0;
    for (Eigen::Index j = 0; j < batch; ++j) {
      const float d = mean_new(i, j) - mean_old(i, j);
      // d/dmean_new = (mean_new - mean_old) / var_new;
      // d/dlog_std_new = 1 - (var_old + d^2) / var_new.
      (*dmean_new)(i, j) = dkl(j) * d * inv_var_new;
      dls += dkl(j) * (1.0f - (var_old + d * d) * inv_var_new);
    }
    (*dlog_std_new)(i) += dls;
  }
}

void SquashedSample(const Matrix& mean, const Matrix& log_std, const Matrix& noise, Matrix* action,
                    Vector* logp) {
  const Eigen::Index act = mean.rows(), batch = mean.cols();
  EnsureShape(act, batch, action);
  EnsureSize(batch, logp);
  for (Eigen::Index j = 0; j < batch; ++j) {
    float sum = 0;
    for (Eigen::Index i = 0; i < act; ++i) {
      const float e = noise(i, j);
      const float a = std::tanh(mean(i, j) + std::exp(log_std(i, j)) * e);
      (*action)(i, j) = a;
      // (u - mean) / std is the noise itself.
      sum += -0.5f * e * e - log_std(i, j) - kHalfLog2Pi - std::log(1.0f - a * a + kSquashEps);
    }
    (*logp)(j) = sum;
  }
}

void SquashedSampleBackward(const Matrix& mean, const Matrix& log_std, const Matrix& noise,
                            const Matrix& daction, const Vector& dlogp, Matrix* dmean,
                            Matrix* dlog_std) {
  const Eigen::Index act = mean.rows(), batch = mean.cols();
  EnsureShape(act, batch, dmean);
  EnsureShape(act, batch, dlog_std);
  for (Eigen::Index j = 0; j < batch; ++j) {
    for (Eigen::Index i = 0; i < act; ++i) {
      const float std_dev = std::exp(log_std(i, j));
      const float a = std::tanh(mean(i, j) + std_dev * noise(i, j));
      const float one_minus_a2 = 1.0f - a * a;
      // dL/du: through tanh, and through -log(1 - tanh(u)^2 + eps) whose derivative is
      // 2 a (1 - a^2) / (1 - a^2 + eps). The Gaussian term has none: (u - mean) / std = noise.
      const float du = daction(i, j) * one_minus_a2 +
                       dlogp(j) * 2.0f * a * one_minus_a2 / (one_minus_a2 + kSquashEps);
      (*dmean)(i, j) = du;
      // du/dlog_std = std * noise; the Gaussian term contributes -1 directly.
      (*dlog_std)(i, j) = du * std_dev * noise(i, j) - dlogp(j);
    }
  }
}

}  // namespace swarm::nn
