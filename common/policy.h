// The Gaussian policy as both sides run it: observations normalised with the learner's
// running statistics, then either (PPO, TPPO) an MLP for the action mean and a
// state-independent log standard deviation, or (SAC, `squashed`) an MLP for the mean and
// the log standard deviation of a tanh-squashed Gaussian. Actors sample from it; the
// learner trains its parameters.
//
// With network.lstm_size > 0 the policy is recurrent (Table 8: cppo with PPO, csac with
// SAC): the hidden layers, all activated, feed an LSTM whose output a linear layer maps to
// the mean (and, squashed, the log standard deviation). Each row (agent) then carries a
// state, h and c; actors keep it from step to step and zero it when an episode ends.
#pragma once

#include <algorithm>
#include <optional>
#include <span>
#include <vector>

#include "common/messages.h"
#include "common/nn/lstm.h"
#include "common/nn/mlp.h"
#include "common/nn/parameters.h"
#include "common/nn/tensor.h"
#include "common/rng.h"
#include "idl/train_config.pb.h"

namespace swarm {

nn::Activation ActivationOf(ActivationKind kind);
// The widths of network.hidden, as an MLP takes them.
std::vector<int> HiddenSizes(const Network& network);

// What an actor refuses to act on (DdsActorChannel): a weight beyond +-kMaxAbsWeight, an
// observation mean beyond +-kMaxAbsObsMean, or an inverse standard deviation outside
// (0, kMaxObsInvStd]. The learner's normaliser gives at most 1e4 (variance + 1e-8).
// A PPO policy's log standard deviations (its last weights) outside [kMinLogStd, kMaxLogStd]
// are absurd too: e^128 made every action NaN, and the learner's intake drops actions beyond
// 100 and log-probabilities beyond 1e4 anyway.
inline constexpr float kMaxAbsWeight = 1e4f, kMaxAbsObsMean = 1e6f, kMaxObsInvStd = 1e5f,
                       kMinLogStd = -20, kMaxLogStd = 4;

// Why `s` is not a policy of `num_weights` weights over `obs_size` observations that an
// actor may act on: "weights-size", "normaliser-size", "non-finite" or "absurd"; null when
// it is one. `log_stds`: how many of the last weights are log standard deviations (PPO and
// TPPO: the action size; SAC: 0).
const char* SnapshotRefusal(const PolicySnapshot& s, int64_t num_weights, int obs_size,
                            int log_stds = 0);
// The log_stds of SnapshotRefusal for `spec`'s policy.
int LogStdWeights(const RunSpec& spec);

// Normalised observations are clipped to [-kObsClip, kObsClip].
inline constexpr float kObsClip = 10.0f;
// One raw observation of n floats into x: (raw - mean) * inv_std clipped to +-kObsClip, or a
// copy when mean is null (no normaliser).
inline void NormalizeObservation(const float* raw, int n, const float* mean, const float* inv_std,
                                 float* __restrict x) {
  if (mean == nullptr) {
    std::copy_n(raw, n, x);
    return;
  }
  for (int k = 0; k < n; ++k)
    x[k] = std::clamp((raw[k] - mean[k]) * inv_std[k], -kObsClip, kObsClip);
}

class GaussianPolicy {
 public:
  GaussianPolicy(int obs_size, int act_size, const Network& network, Rng* init_rng,
                 bool squashed = false);

  int obs_size() const { return obs_size_; }
  int act_size() const { return act_size_; }
  bool recurrent() const { return lstm_.has_value(); }
  // The LSTM's width (0 when feed-forward), and the floats of state per row: h, then c.
  int memory_size() const { return recurrent() ? lstm_->hidden() : 0; }
  int state_size() const { return 2 * memory_size(); }
  // The output network: the whole mean network when feed-forward, the linear layer after
  // the LSTM when recurrent.
  nn::Mlp& mean_net() { return mean_; }
  nn::Tensor& log_std() { return log_std_; }
  // Parameters in snapshot order: the trunk and the LSTM (recurrent), the mean network, then
  // log_std (not when squashed).
  void Register(nn::ParameterSet* params);

  // Learner side. The mean for normalised observations x (obs x cols), caching what
  // BackwardMean needs. Recurrent: x holds `sequences` = cols / steps sequences of `steps`
  // steps, time-major (step t of sequence s in column t * sequences + s); h0, c0
  // (memory x sequences) are their initial states and keep (1 x cols, or nullptr) marks with
  // 0 the steps that start a new episode. Feed-forward policies ignore all four.
  const nn::Matrix& ForwardMean(const nn::Matrix& x, int steps = 1, const nn::Matrix* h0 = nullptr,
                                const nn::Matrix* c0 = nullptr, const nn::Matrix* keep = nullptr);
  // For the last ForwardMean and dL/dmean: adds the parameter gradients.
  void BackwardMean(const nn::Matrix& dmean);
  // Recurrent, after ForwardMean: the hidden state entering each column's step (memory x
  // cols), what the critic sees besides the observation.
  const nn::Matrix& memory() const { return lstm_->entering_hidden(); }
  // Recurrent, after ForwardMean: the LSTM's output at each column's step (memory x cols).
  const nn::Matrix& lstm_output() const { return hs_; }
  // Recurrent, after ForwardMean: the output for one step further in every column, i.e. for
  // x_next (obs x cols, normalised) entering with the state each column's step left (no
  // reset: x_next continues the same episode). SAC's targets take the next action from it.
  // ForwardMean's cache is left alone; no allocation while cols stays the same.
  void NextStepMean(const nn::Matrix& x_next, nn::Matrix* out);

  // Actor side, recurrent policies: the per-row state that Act carries. Act starts it at
  // zero when the number of rows changes.
  void ResetState(int rows);
  // Zeroes the state of rows [first, first + count): their episodes start again.
  void ResetRows(int first, int count);
  // Writes the state, row after row (state_size() floats each: h, then c).
  void CopyState(std::span<float> out) const;

  int64_t num_weights() const { return num_weights_; }
  // The weights of the policy an actor runs for `spec` (its algorithm, network and sizes),
  // counted without building it.
  static int64_t CountWeights(const RunSpec& spec);

  // Takes the weights and normaliser of a snapshot (sizes checked; false if they differ).
  // What comes over DDS has passed SnapshotRefusal before (DdsActorChannel).
  bool Load(const PolicySnapshot& snapshot);
  // `obs` holds `rows` raw observations, row after row. Writes `rows` actions (row-major) and
  // their log-probabilities; deterministic = the mean action. No allocation after the first
  // call with a given number of rows.
  void Act(std::span<const float> obs, int rows, Rng* rng, bool deterministic,
           std::span<float> actions, std::span<float> logp);
  // Replaces the normaliser (empty vectors: none).
  void SetNormalizer(std::vector<float> mean, std::vector<float> inv_std) {
    obs_mean_ = std::move(mean), obs_inv_std_ = std::move(inv_std);
  }
  // Normalises `rows` raw observations (row-major) into columns of `out` (obs x rows).
  void NormalizeInto(std::span<const float> obs, int rows, nn::Matrix* out) const;

 private:
  int obs_size_, act_size_;
  bool squashed_;
  nn::Mlp mean_;
  std::optional<nn::Mlp> trunk_;  // recurrent only
  std::optional<nn::Lstm> lstm_;
  nn::Matrix h_, c_;                            // Act's state, memory x rows
  nn::Matrix features_, hs_, dhs_, dfeatures_;  // ForwardMean / BackwardMean buffers
  nn::Matrix next_features_, next_h_, next_c_;  // NextStepMean's
  nn::Tensor log_std_;
  int64_t num_weights_ = 0;
  std::vector<float> obs_mean_, obs_inv_std_;
  nn::Matrix x_, mu_, noise_, a_, sq_mean_, sq_log_std_;
  nn::Vector lp_, ls_;
};

}  // namespace swarm
