#include "learner/ppo_trainer.h"

#include <algorithm>
#include <numeric>
#include <optional>
#include <span>

#include "common/nn/gaussian.h"
#include "learner/gae.h"

namespace swarm {
namespace {

// 1 - Var(R - V) / Var(R) of the critic's values V and the returns R (0 when R is constant).
float ExplainedVariance(std::span<const float> returns, std::span<const float> values) {
  const int64_t n = static_cast<int64_t>(returns.size());
  double mr = 0, mr2 = 0, me = 0, me2 = 0;
  for (int64_t i = 0; i < n; ++i) {
    const double r = returns[i], e = returns[i] - values[i];
    mr += r, mr2 += r * r, me += e, me2 += e * e;
  }
  const double vr = mr2 / n - (mr / n) * (mr / n), ve = me2 / n - (me / n) * (me / n);
  return vr > 1e-12 ? static_cast<float>(1.0 - ve / vr) : 0.0f;
}

}  // namespace

PpoTrainer::PpoTrainer(const TrainConfig& config, int obs_size, int act_size, uint64_t seed)
    : config_(config),
      obs_size_(obs_size),
      act_size_(act_size),
      rng_(seed),
      policy_(obs_size, act_size, config.network(), &rng_),
      old_policy_(obs_size, act_size, config.network(), &rng_),
      critic_(obs_size + config.network().lstm_size(), HiddenSizes(config.network()), 1,
              ActivationOf(config.network().activation()), &rng_, 1.0f),
      obs_stats_(obs_size),
      unit_(config.network().lstm_size() > 0 ? config.network().sequence_length() : 1) {
  policy_.Register(&params_);
  critic_.Register(&params_);
  adam_ = std::make_unique<nn::Adam>(&params_);
  Reserve(config.buffer_size() + 4096);
}

void PpoTrainer::Reserve(int64_t samples) {
  obs_.reserve(samples * obs_size_);
  actions_.reserve(samples * act_size_);
  for (auto* v : {&logp_, &adv_, &returns_, &values_}) v->reserve(samples);
  if (policy_.recurrent()) {
    keep_.reserve(samples);
    state_.reserve(samples / unit_ * policy_.state_size());
  }
}

void PpoTrainer::RecurrentValues(const Fragment& f, std::vector<float>* values,
                                 std::vector<float>* bootstrap, std::vector<float>* final_value) {
  const int n = f.agents, steps = f.steps, l = unit_, chunks = steps / l;
  const int seqs = chunks * n, mem = policy_.memory_size();
  // Sequence s = c * n + a is agent a's steps [c * l, (c + 1) * l); its step tau sits in
  // column tau * seqs + s, fragment row (c * l + tau) * n + a.
  auto row = [&](int tau, int s) { return static_cast<size_t>((s / n) * l + tau) * n + s % n; };
  nn::Matrix xs(obs_size_, static_cast<Eigen::Index>(l) * seqs), keep(1, xs.cols());
  h0_.resize(mem, seqs);
  c0_.resize(mem, seqs);
  for (int s = 0; s < seqs; ++s) {
    const float* st = &f.initial_state[static_cast<size_t>(s) * 2 * mem];
    h0_.col(s) = Eigen::Map<const nn::Vector>(st, mem);
    c0_.col(s) = Eigen::Map<const nn::Vector>(st + mem, mem);
    for (int tau = 0; tau < l; ++tau) {
      xs.col(tau * seqs + s) = x_.col(row(tau, s));
      keep(0, tau * seqs + s) = tau > 0 && f.dones[row(tau - 1, s)] ? 0.0f : 1.0f;
    }
  }
  policy_.ForwardMean(xs, l, &h0_, &c0_, &keep);
  z_.resize(obs_size_ + mem, xs.cols());
  z_.topRows(obs_size_) = xs;
  z_.bottomRows(mem) = policy_.memory();
  critic_.Infer(z_, &v_);
  values->assign(static_cast<size_t>(steps) * n, 0.0f);
  for (int s = 0; s < seqs; ++s)
    for (int tau = 0; tau < l; ++tau) (*values)[row(tau, s)] = v_(0, tau * seqs + s);
  // The bootstrap row enters with the last step's output (zero after a done); an ended
  // episode's last observation with its step's output.
  const nn::Matrix& out = policy_.lstm_output();
  const int finals = static_cast<int>(f.final_obs.size() / obs_size_);
  nn::Matrix xf;
  policy_.NormalizeInto(f.final_obs, finals, &xf);
  z_.resize(obs_size_ + mem, n + finals);
  for (int a = 0; a < n; ++a) {
    const int s = (chunks - 1) * n + a;
    z_.col(a).head(obs_size_) = x_.col(static_cast<size_t>(steps) * n + a);
    const bool done = f.dones[row(l - 1, s)];
    z_.col(a).tail(mem) = done ? nn::Vector::Zero(mem) : nn::Vector(out.col((l - 1) * seqs + s));
  }
  int k = 0;
  final_value->assign(static_cast<size_t>(steps) * n, 0.0f);
  for (int t = 0; t < steps && k < finals; ++t)
    for (int a = 0; a < n && k < finals; ++a) {
      if (!f.dones[static_cast<size_t>(t) * n + a]) continue;
      z_.col(n + k).head(obs_size_) = xf.col(k);
      z_.col(n + k).tail(mem) = out.col((t % l) * seqs + (t / l) * n + a);
      ++k;
    }
  critic_.Infer(z_, &v_);
  bootstrap->resize(n);
  for (int a = 0; a < n; ++a) (*bootstrap)[a] = v_(0, a);
  k = 0;
  for (size_t i = 0; i < final_value->size() && k < finals; ++i)
    if (f.dones[i]) (*final_value)[i] = v_(0, n + k++);
}

void PpoTrainer::FeedForwardValues(const Fragment& f, std::vector<float>* values,
                                   std::vector<float>* bootstrap, std::vector<float>* final_value) {
  const size_t samples = static_cast<size_t>(f.steps) * f.agents, rows = samples + f.agents;
  critic_.Infer(x_, &v_);
  values->assign(v_.data(), v_.data() + samples);
  bootstrap->assign(v_.data() + samples, v_.data() + rows);
  final_value->assign(samples, 0.0f);
  const int finals = static_cast<int>(f.final_obs.size() / obs_size_);
  if (finals == 0) return;
  nn::Matrix xf, vf;
  policy_.NormalizeInto(f.final_obs, finals, &xf);
  critic_.Infer(xf, &vf);
  int k = 0;
  for (size_t i = 0; i < samples && k < finals; ++i)
    if (f.dones[i]) (*final_value)[i] = vf(0, k++);
}

void PpoTrainer::Add(const Fragment& f) {
  const int n = f.agents, steps = f.steps;
  const size_t rows = static_cast<size_t>(steps + 1) * n;
  if (config_.normalize_observations()) obs_stats_.Add(f.obs, static_cast<int>(rows) - n);
  // Normalise with the current statistics and evaluate the critic on every observation,
  // the bootstrap row included.
  std::vector<float> mean, inv_std;
  if (config_.normalize_observations()) obs_stats_.Normalizer(&mean, &inv_std);
  policy_.SetNormalizer(std::move(mean), std::move(inv_std));
  policy_.NormalizeInto(f.obs, static_cast<int>(rows), &x_);
  const size_t base = size_;
  const size_t samples = static_cast<size_t>(steps) * n;
  // The critic's values of every step and the bootstrap row, (t, a) order, and of the ended
  // episodes' last observations, at their done entries.
  std::vector<float> step_value, bootstrap, final_value;
  if (policy_.recurrent())
    RecurrentValues(f, &step_value, &bootstrap, &final_value);
  else
    FeedForwardValues(f, &step_value, &bootstrap, &final_value);
  // The critic's outputs are normalised returns: back to the returns' units for GAE.
  if (config_.ppo().normalize_values()) {
    std::vector<float> m, inv;
    value_stats_.Normalizer(&m, &inv);
    for (auto* v : {&step_value, &bootstrap, &final_value})
      for (float& x : *v) x = m[0] + x / inv[0];
  }
  obs_.resize((base + samples) * obs_size_);
  actions_.resize((base + samples) * act_size_);
  for (auto* v : {&logp_, &adv_, &returns_, &values_}) v->resize(base + samples);
  if (policy_.recurrent()) {
    keep_.resize(base + samples);
    const size_t per_unit = policy_.state_size(), chunks = steps / unit_;
    state_.resize((base + samples) / unit_ * per_unit);
    // Buffer unit base / unit_ + a * chunks + c is agent a's chunk c.
    for (int a = 0; a < n; ++a)
      for (size_t c = 0; c < chunks; ++c)
        std::copy_n(&f.initial_state[(c * n + a) * per_unit], per_unit,
                    &state_[(base / unit_ + a * chunks + c) * per_unit]);
  }
  // Buffer rows are agent-major (all steps of agent 0, then agent 1, ...): GAE runs over
  // contiguous rows.
  std::vector<float> rewards(steps), values(steps + 1), adv(steps), ret(steps), fin(steps);
  std::vector<unsigned char> dones(steps);
  for (int a = 0; a < n; ++a) {
    for (int t = 0; t < steps; ++t) values[t] = step_value[static_cast<size_t>(t) * n + a];
    values[steps] = bootstrap[a];
    for (int t = 0; t < steps; ++t) {
      const size_t src = static_cast<size_t>(t) * n + a;
      rewards[t] = f.rewards[src];
      dones[t] = f.dones[src];
      fin[t] = final_value[src];
    }
    GaeTruncated(rewards, values, dones, fin, config_.ppo().gamma(), config_.ppo().lambda(), adv,
                 ret);
    for (int t = 0; t < steps; ++t) {
      const size_t src = static_cast<size_t>(t) * n + a;
      const size_t dst = base + static_cast<size_t>(a) * steps + t;
      std::copy_n(x_.col(src).data(), obs_size_, &obs_[dst * obs_size_]);
      std::copy_n(&f.actions[src * act_size_], act_size_, &actions_[dst * act_size_]);
      logp_[dst] = f.logp[src];
      adv_[dst] = adv[t];
      returns_[dst] = ret[t];
      values_[dst] = values[t];
      if (policy_.recurrent()) keep_[dst] = t % unit_ > 0 && dones[t - 1] ? 0.0f : 1.0f;
    }
  }
  size_ += samples;
}

UpdateStats PpoTrainer::Update(double progress) {
  UpdateStats s;
  const int64_t n = size_;
  s.samples = n;
  if (n == 0) return s;
  // Of the critic's values before the update.
  s.explained_variance = ExplainedVariance({returns_.data(), static_cast<size_t>(n)},
                                           {values_.data(), static_cast<size_t>(n)});
  if (config_.ppo().normalize_advantages()) NormalizeAdvantages(std::span<float>(adv_.data(), n));
  const float value_var = NormalizeValueTargets();
  if (config_.algorithm() == TPPO) old_policy_.Load(*Snapshot());
  // As in ML-Agents, whose names Table 5 uses: a linear schedule also takes beta down to
  // 1e-5 and epsilon down to 0.1 over the run (docs/paper-mapping.md).
  const Coefficients k{Scheduled(config_, config_.learning_rate(), progress, 0),
                       Scheduled(config_, config_.ppo().entropy_coef(), progress, 1e-5f),
                       Scheduled(config_, config_.ppo().clip(), progress, 0.1f)};
  s.learning_rate = k.lr;
  const int minibatches = Epochs(k, value_var, &s);
  if (minibatches > 0) {
    const float inv = 1.0f / minibatches;
    for (float* v : {&s.policy_loss, &s.value_loss, &s.entropy, &s.approx_kl, &s.clip_fraction,
                     &s.rollback_fraction, &s.grad_norm})
      *v *= inv;
  }
  ClearBuffer();
  ++version_;
  ++updates_;
  return s;
}

float PpoTrainer::NormalizeValueTargets() {
  if (!config_.ppo().normalize_values()) return 1;
  value_stats_.Add(returns_, static_cast<int>(size_));
  std::vector<float> m, inv;
  value_stats_.Normalizer(&m, &inv);
  for (auto* v : {&returns_, &values_})
    for (float& x : *v) x = (x - m[0]) * inv[0];
  return 1 / (inv[0] * inv[0]);
}

int PpoTrainer::Epochs(const Coefficients& k, float value_var, UpdateStats* s) {
  // Minibatches of whole units (sequences when recurrent, single samples otherwise).
  const int64_t n = size_, units = n / unit_;
  const int mb_units =
      static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(config_.batch_size(), n) / unit_));
  order_.resize(units);
  std::iota(order_.begin(), order_.end(), 0);
  int minibatches = 0;
  for (int epoch = 0; epoch < config_.ppo().epochs(); ++epoch) {
    for (int64_t i = units - 1; i > 0; --i) std::swap(order_[i], order_[rng_.Below(i + 1)]);
    for (int64_t start = 0; start + mb_units <= units; start += mb_units) {
      Gather(start, mb_units);
      MinibatchStep(k, value_var, s);
      ++minibatches;
    }
  }
  return minibatches;
}

void PpoTrainer::MinibatchStep(const Coefficients& k, float value_var, UpdateStats* s) {
  float entropy = 0;
  const PolicyLossTerms terms = PolicyBackward(k, &entropy);
  const float vloss = CriticBackward(k.clip);
  // A non-finite loss or gradient never reaches the weights.
  if (const std::optional<float> norm =
          adam_->ClippedStep({terms.policy_loss, vloss}, config_.max_grad_norm(), k.lr)) {
    s->grad_norm += *norm;
  } else {
    ++s->skipped_minibatches;
  }
  s->policy_loss += terms.policy_loss;
  s->value_loss += vloss * value_var;  // in the returns' units
  s->entropy += entropy;
  s->approx_kl += terms.approx_kl;
  s->clip_fraction += terms.clip_fraction;
  s->rollback_fraction += terms.rollback_fraction;
}

PolicyLossTerms PpoTrainer::PolicyBackward(const Coefficients& k, float* entropy) {
  const int batch = static_cast<int>(x_.cols());
  const bool tppo = config_.algorithm() == TPPO;
  const nn::Matrix& mean = policy_.ForwardMean(x_, unit_, &h0_, &c0_, &keep_mb_);
  ls_ = policy_.log_std().value.col(0);
  nn::GaussianLogProb(mean, ls_, a_, &logp_new_);
  const std::span<const float> logp_new(logp_new_.data(), batch);
  PolicyLossTerms terms = tppo ? TppoLoss(mean, logp_new)
                               : PpoPolicyLoss(logp_new, mb_logp_old_, mb_adv_, k.clip, dlogp_);
  dlogp_vec_ = Eigen::Map<const nn::Vector>(dlogp_.data(), batch);
  dls_ = nn::Vector::Zero(act_size_);
  nn::GaussianLogProbBackward(mean, ls_, a_, dlogp_vec_, &dmean_, &dls_);
  if (tppo) TppoKlBackward(mean);
  terms.policy_loss += MeanBoundLoss({mean.data(), static_cast<size_t>(mean.size())}, batch,
                                     config_.ppo().bound_coef(), kActionMeanBound,
                                     {dmean_.data(), static_cast<size_t>(dmean_.size())});
  *entropy = nn::GaussianEntropy(ls_);
  nn::GaussianEntropyBackward(ls_, -k.beta, &dls_);  // loss term -beta * H
  policy_.BackwardMean(dmean_);
  policy_.log_std().grad.col(0) += dls_;
  return terms;
}

PolicyLossTerms PpoTrainer::TppoLoss(const nn::Matrix& mean, std::span<const float> logp_new) {
  old_mean_ = old_policy_.ForwardMean(x_, unit_, &h0_, &c0_, &keep_mb_);
  old_ls_ = old_policy_.log_std().value.col(0);
  nn::GaussianKl(old_mean_, old_ls_, mean, ls_, &kl_);
  return TppoPolicyLoss(logp_new, mb_logp_old_, mb_adv_,
                        std::span<const float>(kl_.data(), logp_new.size()),
                        config_.ppo().kl_threshold(), config_.ppo().rollback_alpha(), dlogp_, dkl_);
}

void PpoTrainer::TppoKlBackward(const nn::Matrix& mean) {
  dkl_vec_ = Eigen::Map<const nn::Vector>(dkl_.data(), x_.cols());
  nn::GaussianKlBackward(old_mean_, old_ls_, mean, ls_, dkl_vec_, &dmean_kl_, &dls_);
  dmean_ += dmean_kl_;
}

float PpoTrainer::CriticBackward(float clip) {
  const int batch = static_cast<int>(x_.cols());
  const bool rnn = policy_.recurrent();
  if (rnn) {
    z_.resize(obs_size_ + policy_.memory_size(), batch);
    z_.topRows(obs_size_) = x_;
    z_.bottomRows(policy_.memory_size()) = policy_.memory();
  }
  const nn::Matrix& v = critic_.Forward(rnn ? z_ : x_);
  for (int j = 0; j < batch; ++j) mb_v_[j] = v(0, j);
  const float vloss = ValueLoss(mb_v_, mb_val_, mb_ret_, config_.ppo().clip_value(), clip, dvalue_);
  dv_.resize(1, batch);
  for (int j = 0; j < batch; ++j) dv_(0, j) = config_.ppo().value_coef() * dvalue_[j];
  critic_.Backward(dv_);
  return vloss;
}

void PpoTrainer::ClearBuffer() {
  size_ = 0;
  for (auto* v : {&obs_, &actions_, &logp_, &adv_, &returns_, &values_, &keep_, &state_})
    v->clear();
}

void PpoTrainer::Gather(int64_t start, int units) {
  // Step tau of unit j of the minibatch goes to column tau * units + j (time-major).
  const int cols = units * unit_;
  const Eigen::Map<const nn::Matrix> obs(obs_.data(), obs_size_, size_);
  const Eigen::Map<const nn::Matrix> acts(actions_.data(), act_size_, size_);
  x_.resize(obs_size_, cols);
  a_.resize(act_size_, cols);
  for (auto* v : {&mb_logp_old_, &mb_adv_, &mb_ret_, &mb_val_, &dlogp_, &dkl_, &dvalue_, &mb_v_})
    v->resize(cols);
  const bool rnn = policy_.recurrent();
  const int mem = policy_.memory_size();
  if (rnn) {
    h0_.resize(mem, units);
    c0_.resize(mem, units);
    keep_mb_.resize(1, cols);
  }
  for (int j = 0; j < units; ++j) {
    const int64_t u = order_[start + j];
    if (rnn) {
      const float* st = &state_[static_cast<size_t>(u) * 2 * mem];
      h0_.col(j) = Eigen::Map<const nn::Vector>(st, mem);
      c0_.col(j) = Eigen::Map<const nn::Vector>(st + mem, mem);
    }
    for (int tau = 0; tau < unit_; ++tau) {
      const int64_t k = u * unit_ + tau;
      const int c = tau * units + j;
      x_.col(c) = obs.col(k);
      a_.col(c) = acts.col(k);
      mb_logp_old_[c] = logp_[k];
      mb_adv_[c] = adv_[k];
      mb_ret_[c] = returns_[k];
      mb_val_[c] = values_[k];
      if (rnn) keep_mb_(0, c) = keep_[k];
    }
  }
}

std::shared_ptr<PolicySnapshot> PpoTrainer::Snapshot() const {
  auto s = std::make_shared<PolicySnapshot>();
  s->version = version_;
  nn::ParameterSet p;
  const_cast<GaussianPolicy&>(policy_).Register(&p);
  s->weights.resize(p.size());
  p.Flatten(s->weights);
  if (config_.normalize_observations()) obs_stats_.Normalizer(&s->obs_mean, &s->obs_inv_std);
  return s;
}

void PpoTrainer::SaveState(CheckpointState* st) const {
  st->set_obs_size(obs_size_);
  st->set_act_size(act_size_);
  st->clear_weights();
  std::vector<float> w(params_.size());
  params_.Flatten(w);
  *st->mutable_weights() = {w.begin(), w.end()};
  std::vector<float> o(adam_->state_size());
  adam_->FlattenState(o);
  *st->mutable_optimizer() = {o.begin(), o.end()};
  obs_stats_.Save(st->mutable_obs_stats());
  if (config_.ppo().normalize_values()) value_stats_.Save(st->mutable_value_stats());
  st->set_policy_version(version_);
  st->set_updates(updates_);
  SaveRng(rng_, st);
}

bool PpoTrainer::LoadState(const CheckpointState& st) {
  if (st.obs_size() != obs_size_ || st.act_size() != act_size_ ||
      st.weights_size() != params_.size() || st.optimizer_size() != adam_->state_size() ||
      st.obs_stats().mean_size() != obs_size_ || st.obs_stats().m2_size() != obs_size_ ||
      st.rng_state_size() != Rng::kStateWords)
    return false;
  RunningStats values(1);
  if (config_.ppo().normalize_values() && !values.Load(st.value_stats())) return false;
  params_.Unflatten({st.weights().data(), static_cast<size_t>(st.weights_size())});
  adam_->UnflattenState({st.optimizer().data(), static_cast<size_t>(st.optimizer_size())});
  obs_stats_.Load(st.obs_stats());
  value_stats_ = std::move(values);
  version_ = st.policy_version();
  updates_ = st.updates();
  LoadRng(st, &rng_);  // its size was checked above
  return true;
}

}  // namespace swarm
