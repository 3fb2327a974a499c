#include "learner/sac_trainer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <span>

#include "common/nn/gaussian.h"
#include "learner/sac.h"

namespace swarm {
namespace {

// x <- tau * from + (1 - tau) * x over two parameter sets of the same layout.
void SoftUpdate(const nn::ParameterSet& from, nn::ParameterSet* to, float tau) {
  for (size_t i = 0; i < from.tensors().size(); ++i) {
    nn::Matrix& t = to->tensors()[i]->value;
    t = tau * from.tensors()[i]->value + (1.0f - tau) * t;
  }
}

// The floats of a 1 x B row or a vector, for the per-sample losses of sac.h.
std::span<const float> Floats(const nn::Matrix& m) { return {m.data(), size_t(m.size())}; }
std::span<const float> Floats(const nn::Vector& v) { return {v.data(), size_t(v.size())}; }
std::span<float> Floats(nn::Matrix* m) { return {m->data(), size_t(m->size())}; }
std::span<float> Floats(nn::Vector* v) { return {v->data(), size_t(v->size())}; }

}  // namespace

SacTrainer::SacTrainer(const TrainConfig& config, int obs_size, int act_size, uint64_t seed)
    : config_(config),
      obs_size_(obs_size),
      act_size_(act_size),
      rng_(seed),
      policy_(obs_size, act_size, config.network(), &rng_, /*squashed=*/true),
      q1_(obs_size + act_size + config.network().lstm_size(), HiddenSizes(config.network()), 1,
          ActivationOf(config.network().activation()), &rng_),
      q2_(obs_size + act_size + config.network().lstm_size(), HiddenSizes(config.network()), 1,
          ActivationOf(config.network().activation()), &rng_),
      q1_target_(q1_),
      q2_target_(q2_),
      obs_stats_(obs_size),
      unit_(config.network().lstm_size() > 0 ? config.network().sequence_length() : 1),
      memory_(config.network().lstm_size()),
      capacity_(std::max(1, config.buffer_size() / unit_)) {
  policy_.Register(&policy_params_);
  q1_.Register(&q_params_);
  q2_.Register(&q_params_);
  q1_target_.Register(&q_target_params_);
  q2_target_.Register(&q_target_params_);
  log_alpha_.value = nn::Matrix::Constant(1, 1, std::log(config.sac().init_entropy_coef()));
  log_alpha_.grad = nn::Matrix::Zero(1, 1);
  alpha_params_.Add(&log_alpha_);
  policy_adam_ = std::make_unique<nn::Adam>(&policy_params_);
  q_adam_ = std::make_unique<nn::Adam>(&q_params_);
  alpha_adam_ = std::make_unique<nn::Adam>(&alpha_params_);
  target_entropy_ =
      config.sac().target_entropy() != 0 ? config.sac().target_entropy() : -float(act_size);
  const int64_t rows = capacity_ * unit_;
  obs_.resize(rows * obs_size_);
  next_obs_.resize(rows * obs_size_);
  actions_.resize(rows * act_size_);
  rewards_.resize(rows);
  // A batch of whole units: batch_size / sequence_length sequences when recurrent.
  const int units = std::max(1, config.batch_size() / unit_), b = units * unit_;
  const int in = obs_size + act_size + memory_;
  w_.idx.resize(units);
  if (policy_.recurrent()) {
    keep_.resize(rows);
    state_.resize(capacity_ * policy_.state_size());
    w_.h0.resize(memory_, units);
    w_.c0.resize(memory_, units);
    w_.keep.resize(1, b);
  }
  w_.obs.resize(obs_size, b);
  w_.next_obs.resize(obs_size, b);
  w_.xa.resize(in, b);
  w_.xn.resize(in, b);
  for (nn::Matrix* m : {&w_.mean, &w_.ls, &w_.raw_ls, &w_.eps, &w_.action, &w_.daction})
    m->resize(act_size, b);
  for (nn::Matrix* m : {&w_.dq, &w_.dq1, &w_.dq2}) m->resize(1, b);
  w_.dpolicy.resize(2 * act_size, b);
  w_.dlogp.resize(b);
  w_.rewards.resize(b);
  w_.targets.resize(b);
  w_.dones.assign(b, 0);
}

void SacTrainer::Add(const Fragment& f) {
  const int n = f.agents, l = unit_;
  if (config_.normalize_observations())
    obs_stats_.Add(f.obs, static_cast<int>(static_cast<size_t>(f.steps) * n));
  // Unit c * n + a of the fragment is agent a's steps [c * l, (c + 1) * l) (one step when
  // feed-forward); the actor stored the state entering each (recurrent).
  const int64_t units = static_cast<int64_t>(f.steps / l) * n;
  const size_t state = policy_.state_size();
  size_t final_row = 0;
  for (int t = 0; t < f.steps / l * l; ++t)
    for (int a = 0; a < n; ++a) {
      const size_t src = static_cast<size_t>(t) * n + a;
      const int64_t fragment_unit = static_cast<int64_t>(t / l) * n + a;
      const int64_t unit = (next_ + fragment_unit) % capacity_;
      const size_t row = static_cast<size_t>(unit) * l + t % l;
      // Episodes end at the time limit: the next observation of a done step is the
      // episode's last one, and the target still bootstraps from it.
      const float* next =
          f.dones[src] ? &f.final_obs[(final_row++) * obs_size_] : &f.obs[(src + n) * obs_size_];
      std::copy_n(&f.obs[src * obs_size_], obs_size_, &obs_[row * obs_size_]);
      std::copy_n(next, obs_size_, &next_obs_[row * obs_size_]);
      std::copy_n(&f.actions[src * act_size_], act_size_, &actions_[row * act_size_]);
      rewards_[row] = f.rewards[src];
      if (policy_.recurrent()) {
        keep_[row] = t % l > 0 && f.dones[src - n] ? 0.0f : 1.0f;
        if (t % l == 0)
          std::copy_n(&f.initial_state[fragment_unit * state], state, &state_[unit * state]);
      }
    }
  next_ = (next_ + units) % capacity_;
  size_ = std::min(size_ + units, capacity_);
  if (size_ * l >= std::max<int64_t>(w_.obs.cols(), config_.sac().buffer_init_steps()))
    owed_ += static_cast<double>(f.steps) * n * config_.sac().updates_per_step() /
             config_.sac().steps_per_update();
}

bool SacTrainer::Ready() const { return owed_ >= 1.0; }

void SacTrainer::SampleBatch() {
  for (int& i : w_.idx) i = static_cast<int>(rng_.Below(size_));
  const int units = static_cast<int>(w_.idx.size()), l = unit_, mem = memory_;
  const float* mean = mean_obs_.empty() ? nullptr : mean_obs_.data();
  const float* inv_std = inv_std_obs_.data();
  for (int j = 0; j < units; ++j) {
    const size_t unit = static_cast<size_t>(w_.idx[j]);
    if (policy_.recurrent()) {
      const float* st = &state_[unit * 2 * mem];
      w_.h0.col(j) = Eigen::Map<const nn::Vector>(st, mem);
      w_.c0.col(j) = Eigen::Map<const nn::Vector>(st + mem, mem);
    }
    for (int tau = 0; tau < l; ++tau) {
      const size_t row = unit * l + tau;
      const int c = tau * units + j;
      NormalizeObservation(&obs_[row * obs_size_], obs_size_, mean, inv_std, w_.obs.col(c).data());
      NormalizeObservation(&next_obs_[row * obs_size_], obs_size_, mean, inv_std,
                           w_.next_obs.col(c).data());
      std::copy_n(&actions_[row * act_size_], act_size_, w_.xa.col(c).data() + obs_size_);
      w_.rewards[c] = rewards_[row];
      if (policy_.recurrent()) w_.keep(0, c) = keep_[row];
    }
  }
  w_.xa.topRows(obs_size_) = w_.obs;
  w_.xn.topRows(obs_size_) = w_.next_obs;
}

void SacTrainer::SplitPolicyOutput(const nn::Matrix& out, nn::Matrix* mean, nn::Matrix* ls,
                                   nn::Matrix* raw_ls) const {
  *mean = out.topRows(act_size_);
  nn::ClampLogStd(out.bottomRows(act_size_), ls);
  if (raw_ls != nullptr) *raw_ls = out.bottomRows(act_size_);
}

void SacTrainer::FillNoise(nn::Matrix* eps) {
  for (Eigen::Index i = 0; i < eps->size(); ++i) eps->data()[i] = static_cast<float>(rng_.Normal());
}

const nn::Matrix& SacTrainer::UnrollPolicy() {
  const nn::Matrix& out = policy_.ForwardMean(w_.obs, unit_, &w_.h0, &w_.c0, &w_.keep);
  // The state a step's observation enters with, and the one its next observation enters
  // with (the step's output: a done step's next observation still belongs to its episode).
  w_.xa.bottomRows(memory_) = policy_.memory();
  w_.xn.bottomRows(memory_) = policy_.lstm_output();
  return out;
}

void SacTrainer::Targets(float alpha) {
  // A fresh action from the current policy at the next observations.
  if (policy_.recurrent()) {
    policy_.NextStepMean(w_.next_obs, &w_.out);
  } else {
    policy_.mean_net().Infer(w_.next_obs, &w_.out);
  }
  SplitPolicyOutput(w_.out, &w_.mean, &w_.ls, nullptr);
  FillNoise(&w_.eps);
  nn::SquashedSample(w_.mean, w_.ls, w_.eps, &w_.action, &w_.logp);
  w_.xn.middleRows(obs_size_, act_size_) = w_.action;
  q1_target_.Infer(w_.xn, &w_.q1);
  q2_target_.Infer(w_.xn, &w_.q2);
  SacTargets(w_.rewards, w_.dones, Floats(w_.q1), Floats(w_.q2), Floats(w_.logp), alpha,
             config_.sac().gamma(), w_.targets);
}

float SacTrainer::CriticLoss() {
  float qloss = 0;
  for (nn::Mlp* q : {&q1_, &q2_}) {
    qloss += QLoss(Floats(q->Forward(w_.xa)), w_.targets, Floats(&w_.dq));
    q->Backward(w_.dq);
  }
  return qloss;
}

float SacTrainer::PolicyLoss(const nn::Matrix& out, float alpha) {
  // Through the critics by the reparameterised action.
  SplitPolicyOutput(out, &w_.mean, &w_.ls, &w_.raw_ls);
  nn::SquashedSample(w_.mean, w_.ls, w_.eps, &w_.action, &w_.logp);
  w_.xa.middleRows(obs_size_, act_size_) = w_.action;
  const nn::Matrix& q1p = q1_.Forward(w_.xa);
  const nn::Matrix& q2p = q2_.Forward(w_.xa);
  const float ploss = SacPolicyLoss(Floats(w_.logp), Floats(q1p), Floats(q2p), alpha,
                                    Floats(&w_.dlogp), Floats(&w_.dq1), Floats(&w_.dq2));
  q1_.Backward(w_.dq1, &w_.dx1);
  q2_.Backward(w_.dq2, &w_.dx2);
  q_params_.ZeroGrad();  // the critics only pass the gradient on to the action
  w_.daction = w_.dx1.middleRows(obs_size_, act_size_) + w_.dx2.middleRows(obs_size_, act_size_);
  nn::SquashedSampleBackward(w_.mean, w_.ls, w_.eps, w_.daction, w_.dlogp, &w_.dmean, &w_.dls);
  // The clamp of log_std passes no gradient where it is active.
  for (Eigen::Index i = 0; i < w_.dls.size(); ++i)
    if (nn::LogStdClamped(w_.raw_ls.data()[i])) w_.dls.data()[i] = 0;
  w_.dpolicy.topRows(act_size_) = w_.dmean;
  w_.dpolicy.bottomRows(act_size_) = w_.dls;
  return ploss;
}

void SacTrainer::GradientStep(float lr, UpdateStats* s) {
  SampleBatch();
  const float alpha = this->alpha();
  // Recurrent: one pass of the policy serves the critics' inputs, the targets' next step and
  // the policy step (its parameters do not change before that step).
  const nn::Matrix* out = policy_.recurrent() ? &UnrollPolicy() : nullptr;
  Targets(alpha);
  // Critics.
  const float qloss = CriticLoss();
  if (!q_adam_->ClippedStep({qloss}, config_.max_grad_norm(), lr)) ++s->skipped_minibatches;
  // Policy.
  if (out == nullptr) out = &policy_.mean_net().Forward(w_.obs);
  FillNoise(&w_.eps);
  const float ploss = PolicyLoss(*out, alpha);
  policy_.BackwardMean(w_.dpolicy);
  if (!policy_adam_->ClippedStep({ploss}, config_.max_grad_norm(), lr)) ++s->skipped_minibatches;
  // Entropy coefficient.
  float dla = 0;
  AlphaLoss(log_alpha_.value(0, 0), Floats(w_.logp), target_entropy_, &dla);
  log_alpha_.grad(0, 0) = dla;
  if (std::isfinite(dla)) alpha_adam_->Step(lr);
  alpha_params_.ZeroGrad();
  SoftUpdate(q_params_, &q_target_params_, config_.sac().tau());
  double mean_logp = 0;
  for (float l : Floats(w_.logp)) mean_logp += l;
  s->policy_loss += ploss;
  s->value_loss += qloss;
  s->entropy += static_cast<float>(-mean_logp / w_.logp.size());
}

UpdateStats SacTrainer::Update(double progress) {
  UpdateStats s;
  const int steps = static_cast<int>(owed_);
  owed_ -= steps;
  if (config_.normalize_observations()) {
    obs_stats_.Normalizer(&mean_obs_, &inv_std_obs_);
    policy_.SetNormalizer(mean_obs_, inv_std_obs_);
  }
  const float lr = Scheduled(config_, config_.learning_rate(), progress);
  s.learning_rate = lr;
  for (int i = 0; i < steps; ++i) GradientStep(lr, &s);
  if (steps > 0) {
    s.policy_loss /= steps, s.value_loss /= steps, s.entropy /= steps;
    s.samples = static_cast<int64_t>(steps) * w_.obs.cols();
  }
  s.alpha = alpha();
  ++version_;
  ++updates_;
  return s;
}

std::shared_ptr<PolicySnapshot> SacTrainer::Snapshot() const {
  auto s = std::make_shared<PolicySnapshot>();
  s->version = version_;
  s->weights.resize(policy_params_.size());
  policy_params_.Flatten(s->weights);
  if (config_.normalize_observations()) obs_stats_.Normalizer(&s->obs_mean, &s->obs_inv_std);
  return s;
}

std::vector<float> SacTrainer::Weights() const {
  std::vector<float> w(policy_params_.size() + q_params_.size() + q_target_params_.size() + 1);
  size_t at = 0;
  for (const nn::ParameterSet* p : {&policy_params_, &q_params_, &q_target_params_}) {
    p->Flatten(std::span<float>(w.data() + at, p->size()));
    at += p->size();
  }
  w[at] = log_alpha_.value(0, 0);
  return w;
}

void SacTrainer::SaveState(CheckpointState* st) const {
  st->set_obs_size(obs_size_);
  st->set_act_size(act_size_);
  const std::vector<float> w = Weights();
  *st->mutable_weights() = {w.begin(), w.end()};
  std::vector<float> o;
  for (const nn::Adam* a : {policy_adam_.get(), q_adam_.get(), alpha_adam_.get()}) {
    std::vector<float> part(a->state_size());
    a->FlattenState(part);
    o.insert(o.end(), part.begin(), part.end());
  }
  *st->mutable_optimizer() = {o.begin(), o.end()};
  obs_stats_.Save(st->mutable_obs_stats());
  st->set_policy_version(version_);
  st->set_updates(updates_);
  SaveRng(rng_, st);
  if (config_.sac().save_replay_buffer()) {
    // size, next, owed, then the arrays (recurrent: with the reset masks and states).
    std::string& b = *st->mutable_replay_buffer();
    b.clear();
    auto put = [&b](const void* p, size_t n) {
      if (n > 0) b.append(static_cast<const char*>(p), n);
    };
    put(&size_, sizeof(size_));
    put(&next_, sizeof(next_));
    put(&owed_, sizeof(owed_));
    for (const std::vector<float>* v : {&obs_, &next_obs_, &actions_, &rewards_, &keep_, &state_})
      put(v->data(), v->size() * sizeof(float));
  }
}

bool SacTrainer::LoadState(const CheckpointState& st) {
  int64_t adam_size =
      policy_adam_->state_size() + q_adam_->state_size() + alpha_adam_->state_size();
  const size_t replay_bytes = 2 * sizeof(int64_t) + sizeof(double) +
                              (obs_.size() + next_obs_.size() + actions_.size() + rewards_.size() +
                               keep_.size() + state_.size()) *
                                  sizeof(float);
  if (st.obs_size() != obs_size_ || st.act_size() != act_size_ ||
      st.weights_size() != static_cast<int>(Weights().size()) || st.optimizer_size() != adam_size ||
      st.obs_stats().mean_size() != obs_size_ || st.obs_stats().m2_size() != obs_size_ ||
      st.rng_state_size() != Rng::kStateWords ||
      (st.has_replay_buffer() && st.replay_buffer().size() != replay_bytes))
    return false;
  size_t at = 0;
  for (nn::ParameterSet* p : {&policy_params_, &q_params_, &q_target_params_}) {
    p->Unflatten({st.weights().data() + at, static_cast<size_t>(p->size())});
    at += p->size();
  }
  log_alpha_.value(0, 0) = st.weights(static_cast<int>(at));
  at = 0;
  for (nn::Adam* a : {policy_adam_.get(), q_adam_.get(), alpha_adam_.get()}) {
    a->UnflattenState({st.optimizer().data() + at, static_cast<size_t>(a->state_size())});
    at += a->state_size();
  }
  obs_stats_.Load(st.obs_stats());
  version_ = st.policy_version();
  updates_ = st.updates();
  LoadRng(st, &rng_);  // its size was checked above
  if (st.has_replay_buffer()) {
    const char* p = st.replay_buffer().data();
    auto get = [&p](void* dst, size_t n) {
      if (n > 0) std::memcpy(dst, p, n);
      p += n;
    };
    get(&size_, sizeof(size_));
    get(&next_, sizeof(next_));
    get(&owed_, sizeof(owed_));
    for (std::vector<float>* v : {&obs_, &next_obs_, &actions_, &rewards_, &keep_, &state_})
      get(v->data(), v->size() * sizeof(float));
  }
  return true;
}

}  // namespace swarm
