#include "common/policy.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "common/nn/gaussian.h"

namespace swarm {

nn::Activation ActivationOf(ActivationKind kind) {
  return kind == RELU ? nn::Activation::kRelu : nn::Activation::kTanh;
}

std::vector<int> HiddenSizes(const Network& network) {
  return {network.hidden().begin(), network.hidden().end()};
}

namespace {

std::vector<int> MeanHidden(const Network& n) {
  if (n.lstm_size() > 0) return {};  // after the LSTM: one linear layer
  return HiddenSizes(n);
}

}  // namespace

GaussianPolicy::GaussianPolicy(int obs_size, int act_size, const Network& network, Rng* init_rng,
                               bool squashed)
    : obs_size_(obs_size),
      act_size_(act_size),
      squashed_(squashed),
      mean_(network.lstm_size() > 0 ? network.lstm_size() : obs_size, MeanHidden(network),
            squashed ? 2 * act_size : act_size, ActivationOf(network.activation()), init_rng,
            0.01f) {
  if (network.lstm_size() > 0) {
    if (network.hidden_size() == 0)
      throw std::invalid_argument("GaussianPolicy: a recurrent policy needs hidden layers");
    const std::vector<int> hidden(network.hidden().begin(), network.hidden().end() - 1);
    trunk_.emplace(obs_size, hidden, network.hidden(network.hidden_size() - 1),
                   ActivationOf(network.activation()), init_rng, std::sqrt(2.0f),
                   /*activate_output=*/true);
    lstm_.emplace(trunk_->out(), network.lstm_size(), init_rng);
  }
  log_std_.value = nn::Matrix::Constant(act_size, 1, network.init_log_std());
  log_std_.grad = nn::Matrix::Zero(act_size, 1);
  nn::ParameterSet p;
  Register(&p);
  num_weights_ = p.size();
}

void GaussianPolicy::Register(nn::ParameterSet* params) {
  if (recurrent()) {
    trunk_->Register(params);
    lstm_->Register(params);
  }
  mean_.Register(params);
  if (!squashed_) params->Add(&log_std_);
}

int LogStdWeights(const RunSpec& spec) {
  return spec.config.algorithm() == SAC ? 0 : spec.act_size;
}

const char* SnapshotRefusal(const PolicySnapshot& s, int64_t num_weights, int obs_size,
                            int log_stds) {
  if (static_cast<int64_t>(s.weights.size()) != num_weights) return "weights-size";
  if (!s.obs_mean.empty() && (static_cast<int>(s.obs_mean.size()) != obs_size ||
                              s.obs_inv_std.size() != s.obs_mean.size()))
    return "normaliser-size";
  if (s.obs_mean.empty() && !s.obs_inv_std.empty()) return "normaliser-size";
  bool finite = true, sane = true;
  for (float w : s.weights) {
    finite &= std::isfinite(w);
    sane &= std::abs(w) <= kMaxAbsWeight;
  }
  for (float m : s.obs_mean) {
    finite &= std::isfinite(m);
    sane &= std::abs(m) <= kMaxAbsObsMean;
  }
  for (float v : s.obs_inv_std) {
    finite &= std::isfinite(v);
    sane &= v > 0 && v <= kMaxObsInvStd;
  }
  if (!finite) return "non-finite";
  for (size_t i = s.weights.size() - std::min<size_t>(s.weights.size(), log_stds);
       i < s.weights.size(); ++i)
    sane &= s.weights[i] >= kMinLogStd && s.weights[i] <= kMaxLogStd;
  return sane ? nullptr : "absurd";
}

int64_t GaussianPolicy::CountWeights(const RunSpec& spec) {
  // Arithmetic, not a policy built: a RunSpec off the wire may ask for huge layers.
  const Network& n = spec.config.network();
  const bool squashed = spec.config.algorithm() == SAC;
  const int64_t act = spec.act_size, out = squashed ? 2 * act : act;
  int64_t count = 0;
  auto dense = [&](int64_t in, int64_t width) { count += in * width + width; };
  int64_t in = spec.obs_size;
  if (n.lstm_size() > 0) {
    for (int w : n.hidden()) dense(in, w), in = w;  // the trunk, every layer activated
    const int64_t h = n.lstm_size();
    count += 4 * h * in + 4 * h * h + 4 * h;  // wx, wh, bias
    dense(h, out);
  } else {
    for (int w : n.hidden()) dense(in, w), in = w;
    dense(in, out);
  }
  if (!squashed) count += act;  // log_std
  return count;
}

bool GaussianPolicy::Load(const PolicySnapshot& s) {
  if (static_cast<int64_t>(s.weights.size()) != num_weights_) return false;
  if (!s.obs_mean.empty() && (static_cast<int>(s.obs_mean.size()) != obs_size_ ||
                              s.obs_inv_std.size() != s.obs_mean.size()))
    return false;
  nn::ParameterSet p;
  Register(&p);
  p.Unflatten(s.weights);
  obs_mean_ = s.obs_mean;
  obs_inv_std_ = s.obs_inv_std;
  return true;
}

void GaussianPolicy::NormalizeInto(std::span<const float> obs, int rows, nn::Matrix* out) const {
  if (out->rows() != obs_size_ || out->cols() != rows) out->resize(obs_size_, rows);
  const float* mean = obs_mean_.empty() ? nullptr : obs_mean_.data();
  for (int r = 0; r < rows; ++r)
    NormalizeObservation(&obs[static_cast<size_t>(r) * obs_size_], obs_size_, mean,
                         obs_inv_std_.data(), out->col(r).data());
}

const nn::Matrix& GaussianPolicy::ForwardMean(const nn::Matrix& x, int steps, const nn::Matrix* h0,
                                              const nn::Matrix* c0, const nn::Matrix* keep) {
  if (!recurrent()) return mean_.Forward(x);
  const nn::Matrix& f = trunk_->Forward(x);
  lstm_->Forward(f, steps, *h0, *c0, &hs_, keep);
  return mean_.Forward(hs_);
}

void GaussianPolicy::NextStepMean(const nn::Matrix& x_next, nn::Matrix* out) {
  trunk_->Infer(x_next, &next_features_);
  next_h_ = hs_;
  next_c_ = lstm_->cell();
  lstm_->Step(next_features_, &next_h_, &next_c_);
  mean_.Infer(next_h_, out);
}

void GaussianPolicy::BackwardMean(const nn::Matrix& dmean) {
  if (!recurrent()) return mean_.Backward(dmean);
  mean_.Backward(dmean, &dhs_);
  lstm_->Backward(dhs_, &dfeatures_);
  trunk_->Backward(dfeatures_);
}

void GaussianPolicy::ResetState(int rows) {
  h_.setZero(memory_size(), rows);
  c_.setZero(memory_size(), rows);
}

void GaussianPolicy::ResetRows(int first, int count) {
  h_.middleCols(first, count).setZero();
  c_.middleCols(first, count).setZero();
}

void GaussianPolicy::CopyState(std::span<float> out) const {
  const int n = memory_size();
  for (Eigen::Index r = 0; r < h_.cols(); ++r) {
    std::copy_n(h_.col(r).data(), n, &out[r * 2 * n]);
    std::copy_n(c_.col(r).data(), n, &out[r * 2 * n + n]);
  }
}

void GaussianPolicy::Act(std::span<const float> obs, int rows, Rng* rng, bool deterministic,
                         std::span<float> actions, std::span<float> logp) {
  NormalizeInto(obs, rows, &x_);
  if (recurrent()) {
    if (h_.cols() != rows) ResetState(rows);
    trunk_->Infer(x_, &features_);
    lstm_->Step(features_, &h_, &c_);
    mean_.Infer(h_, &mu_);
  } else {
    mean_.Infer(x_, &mu_);
  }
  if (squashed_) {
    sq_mean_ = mu_.topRows(act_size_);
    nn::ClampLogStd(mu_.bottomRows(act_size_), &sq_log_std_);
    if (noise_.rows() != act_size_ || noise_.cols() != rows) noise_.resize(act_size_, rows);
    for (int r = 0; r < rows; ++r)
      for (int k = 0; k < act_size_; ++k)
        noise_(k, r) = deterministic ? 0.0f : static_cast<float>(rng->Normal());
    nn::SquashedSample(sq_mean_, sq_log_std_, noise_, &a_, &lp_);
    for (int r = 0; r < rows; ++r) {
      for (int k = 0; k < act_size_; ++k)
        actions[static_cast<size_t>(r) * act_size_ + k] = a_(k, r);
      logp[r] = lp_(r);
    }
    return;
  }
  if (noise_.rows() != act_size_ || noise_.cols() != rows) {
    noise_.resize(act_size_, rows);
    a_.resize(act_size_, rows);
  }
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < act_size_; ++k) {
      const float n = deterministic ? 0.0f : static_cast<float>(rng->Normal());
      noise_(k, r) = n;
      a_(k, r) = deterministic ? mu_(k, r) : mu_(k, r) + std::exp(log_std_.value(k, 0)) * n;
      actions[static_cast<size_t>(r) * act_size_ + k] = a_(k, r);
    }
  ls_ = log_std_.value.col(0);
  nn::GaussianLogProb(mu_, ls_, a_, &lp_);
  for (int r = 0; r < rows; ++r) logp[r] = lp_(r);
}

}  // namespace swarm
