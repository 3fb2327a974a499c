#include "learner/ppo_trainer.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/nn/gaussian.h"
#include "common/nn/schedule.h"
#include "learner/gae.h"
#include "learner/ppo.h"

namespace swarm {
namespace {

std::vector<int> Hidden(const Network& n) { return {n.hidden().begin(), n.hidden().end()}; }

}  // namespace

PpoTrainer::PpoTrainer(const TrainConfig& config, int obs_size, int act_size, uint64_t seed)
    : config_(config),
      obs_size_(obs_size),
      act_size_(act_size),
      rng_(seed),
      policy_(obs_size, act_size, config.network(), &rng_),
      old_policy_(obs_size, act_size, config.network(), &rng_),
      critic_(obs_size, Hidden(config.network()), 1, ActivationOf(config.network().activation()),
              &rng_, 1.0f),
      obs_stats_(obs_size) {
  policy_.Register(&params_);
  critic_.Register(&params_);
  adam_ = std::make_unique<nn::Adam>(&params_);
  Reserve(config.buffer_size() + 4096);
}

void PpoTrainer::Reserve(int64_t samples) {
  obs_.reserve(samples * obs_size_);
  actions_.reserve(samples * act_size_);
  for (auto* v : {&logp_, &adv_, &returns_, &values_}) v->reserve(samples);
}

void PpoTrainer::Add(const Fragment& f) {
  const int n = f.agents, steps = f.steps;
  const size_t rows = static_cast<size_t>(steps + 1) * n;
  if (config_.normalize_observations()) obs_stats_.Add(f.obs, static_cast<int>(rows) - n);
  // Normalise with the current statistics and evaluate the critic on every observation,
  // the bootstrap row included.
  const auto stats = Snapshot();
  policy_.SetNormalizer(stats->obs_mean, stats->obs_inv_std);
  policy_.NormalizeInto(f.obs, static_cast<int>(rows), &x_);
  critic_.Infer(x_, &v_);
  const size_t base = size_;
  const size_t samples = static_cast<size_t>(steps) * n;
  obs_.resize((base + samples) * obs_size_);
  actions_.resize((base + samples) * act_size_);
  for (auto* v : {&logp_, &adv_, &returns_, &values_}) v->resize(base + samples);
  // Values of the ended episodes' last observations, in (t, a) order of the done entries.
  const int finals = static_cast<int>(f.final_obs.size() / obs_size_);
  std::vector<float> final_value(samples, 0.0f);
  if (finals > 0) {
    nn::Matrix xf, vf;
    policy_.NormalizeInto(f.final_obs, finals, &xf);
    critic_.Infer(xf, &vf);
    int k = 0;
    for (size_t i = 0; i < samples && k < finals; ++i)
      if (f.dones[i]) final_value[i] = vf(0, k++);
  }
  // Buffer rows are agent-major (all steps of agent 0, then agent 1, ...): GAE runs over
  // contiguous rows.
  std::vector<float> rewards(steps), values(steps + 1), adv(steps), ret(steps), fin(steps);
  std::vector<unsigned char> dones(steps);
  for (int a = 0; a < n; ++a) {
    for (int t = 0; t <= steps; ++t) values[t] = v_(0, static_cast<size_t>(t) * n + a);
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
    }
  }
  size_ += samples;
}

UpdateStats PpoTrainer::Update(double progress) {
  UpdateStats s;
  const int64_t n = size_;
  s.samples = n;
  if (n == 0) return s;
  // Explained variance of the critic's values before the update.
  {
    double mr = 0, mr2 = 0, me = 0, me2 = 0;
    for (int64_t i = 0; i < n; ++i) {
      const double r = returns_[i], e = returns_[i] - values_[i];
      mr += r, mr2 += r * r, me += e, me2 += e * e;
    }
    const double vr = mr2 / n - (mr / n) * (mr / n), ve = me2 / n - (me / n) * (me / n);
    s.explained_variance = vr > 1e-12 ? static_cast<float>(1.0 - ve / vr) : 0.0f;
  }
  if (config_.ppo().normalize_advantages()) NormalizeAdvantages(std::span<float>(adv_.data(), n));
  const bool tppo = config_.algorithm() == TPPO;
  if (tppo) old_policy_.Load(*Snapshot());
  const float lr = nn::ScheduledRate(
      config_.schedule() == LINEAR ? nn::Schedule::kLinear : nn::Schedule::kConstant,
      config_.learning_rate(), static_cast<int64_t>(progress * 1e9), 1000000000);
  s.learning_rate = lr;
  const int batch = std::min<int64_t>(config_.batch_size(), n);
  const float beta = config_.ppo().entropy_coef();
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0);
  const Eigen::Map<const nn::Matrix> obs(obs_.data(), obs_size_, n);
  const Eigen::Map<const nn::Matrix> acts(actions_.data(), act_size_, n);
  int minibatches = 0;
  for (int epoch = 0; epoch < config_.ppo().epochs(); ++epoch) {
    for (int64_t i = n - 1; i > 0; --i) std::swap(order_[i], order_[rng_.Below(i + 1)]);
    for (int64_t start = 0; start + batch <= n; start += batch) {
      x_.resize(obs_size_, batch);
      a_.resize(act_size_, batch);
      for (auto* v :
           {&mb_logp_old_, &mb_adv_, &mb_ret_, &mb_val_, &dlogp_, &dkl_, &dvalue_, &mb_v_})
        v->resize(batch);
      for (int j = 0; j < batch; ++j) {
        const int k = order_[start + j];
        x_.col(j) = obs.col(k);
        a_.col(j) = acts.col(k);
        mb_logp_old_[j] = logp_[k];
        mb_adv_[j] = adv_[k];
        mb_ret_[j] = returns_[k];
        mb_val_[j] = values_[k];
      }
      // Policy.
      const nn::Matrix& mean = policy_.mean_net().Forward(x_);
      ls_ = policy_.log_std().value.col(0);
      nn::GaussianLogProb(mean, ls_, a_, &logp_new_);
      const std::span<const float> logp_new(logp_new_.data(), batch);
      PolicyLossTerms terms;
      if (tppo) {
        old_policy_.mean_net().Infer(x_, &old_mean_);
        old_ls_ = old_policy_.log_std().value.col(0);
        nn::GaussianKl(old_mean_, old_ls_, mean, ls_, &kl_);
        terms = TppoPolicyLoss(
            logp_new, mb_logp_old_, mb_adv_, std::span<const float>(kl_.data(), batch),
            config_.ppo().kl_threshold(), config_.ppo().rollback_alpha(), dlogp_, dkl_);
      } else {
        terms = PpoPolicyLoss(logp_new, mb_logp_old_, mb_adv_, config_.ppo().clip(), dlogp_);
      }
      dlogp_vec_ = Eigen::Map<const nn::Vector>(dlogp_.data(), batch);
      dls_ = nn::Vector::Zero(act_size_);
      nn::GaussianLogProbBackward(mean, ls_, a_, dlogp_vec_, &dmean_, &dls_);
      if (tppo) {
        dkl_vec_ = Eigen::Map<const nn::Vector>(dkl_.data(), batch);
        nn::GaussianKlBackward(old_mean_, old_ls_, mean, ls_, dkl_vec_, &dmean_kl_, &dls_);
        dmean_ += dmean_kl_;
      }
      const float entropy = nn::GaussianEntropy(ls_);
      nn::GaussianEntropyBackward(ls_, -beta, &dls_);  // loss term -beta * H
      policy_.mean_net().Backward(dmean_);
      policy_.log_std().grad.col(0) += dls_;
      // Critic.
      const nn::Matrix& v = critic_.Forward(x_);
      for (int j = 0; j < batch; ++j) mb_v_[j] = v(0, j);
      const float vloss = ValueLoss(mb_v_, mb_val_, mb_ret_, config_.ppo().clip_value(),
                                    config_.ppo().clip(), dvalue_);
      dv_.resize(1, batch);
      for (int j = 0; j < batch; ++j) dv_(0, j) = config_.ppo().value_coef() * dvalue_[j];
      critic_.Backward(dv_);
      // A non-finite loss or gradient never reaches the weights.
      const bool finite =
          std::isfinite(terms.policy_loss) && std::isfinite(vloss) && params_.GradFinite();
      if (finite) {
        s.grad_norm += params_.ClipGradNorm(config_.max_grad_norm());
        adam_->Step(lr);
      } else {
        ++s.skipped_minibatches;
      }
      params_.ZeroGrad();
      s.policy_loss += terms.policy_loss;
      s.value_loss += vloss;
      s.entropy += entropy;
      s.approx_kl += terms.approx_kl;
      s.clip_fraction += terms.clip_fraction;
      ++minibatches;
    }
  }
  if (minibatches > 0) {
    const float inv = 1.0f / minibatches;
    for (float* v :
         {&s.policy_loss, &s.value_loss, &s.entropy, &s.approx_kl, &s.clip_fraction, &s.grad_norm})
      *v *= inv;
  }
  size_ = 0;
  obs_.clear(), actions_.clear(), logp_.clear(), adv_.clear(), returns_.clear(), values_.clear();
  ++version_;
  ++updates_;
  return s;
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
  st->set_policy_version(version_);
  st->set_updates(updates_);
  st->clear_rng_state();
  for (int i = 0; i < 4; ++i) st->add_rng_state(rng_.state()[i]);
}

bool PpoTrainer::LoadState(const CheckpointState& st) {
  if (st.obs_size() != obs_size_ || st.act_size() != act_size_ ||
      st.weights_size() != params_.size() || st.optimizer_size() != adam_->state_size() ||
      st.obs_stats().mean_size() != obs_size_ || st.obs_stats().m2_size() != obs_size_ ||
      st.rng_state_size() != 4)
    return false;
  params_.Unflatten({st.weights().data(), static_cast<size_t>(st.weights_size())});
  adam_->UnflattenState({st.optimizer().data(), static_cast<size_t>(st.optimizer_size())});
  obs_stats_.Load(st.obs_stats());
  version_ = st.policy_version();
  updates_ = st.updates();
  uint64_t r[4];
  for (int i = 0; i < 4; ++i) r[i] = st.rng_state(i);
  rng_.set_state(r);
  return true;
}

}  // namespace swarm
