#include "learner/config.h"

namespace swarm {

TrainConfig LoadTrainConfig(const std::string& path, const std::vector<std::string>& sets) {
  TrainConfig config = LoadValidated<TrainConfig>(path, ValidateTrainConfig);
  for (const std::string& text : sets) {
    TrainConfig fields;
    TextProtoFile::Parse(path + " --set", text, &fields);
    if (fields.network().hidden_size() > 0) config.mutable_network()->clear_hidden();
    config.MergeFrom(fields);
    try {
      ValidateTrainConfig(config, nullptr);
    } catch (const ConfigError& e) {
      throw ConfigError(path + " with --set '" + text + "': " + e.what());
    }
  }
  return config;
}

void ValidateTrainConfig(const TrainConfig& c, const TextProtoFile* file) {
  const FieldChecker k(file, "config");
  k.AllFinite(c);
  const Network& n = c.network();
  if (n.hidden_size() == 0) k.Fail("network.hidden", "needs at least one hidden layer");
  if (n.hidden_size() > kMaxHiddenLayers)
    k.Fail("network.hidden", "at most " + std::to_string(kMaxHiddenLayers) +
                                 " hidden layers (got " + std::to_string(n.hidden_size()) + ")");
  for (int i = 0; i < n.hidden_size(); ++i)
    k.InRange("network.hidden[" + std::to_string(i) + "]", n.hidden(i), 1, 4096);
  k.InRange("network.lstm_size", n.lstm_size(), 0, 4096);
  k.InRange("network.sequence_length", n.sequence_length(), 1, 1024);
  // Recurrent policies (PPO, TPPO and SAC) train on whole sequences.
  if (n.lstm_size() > 0 && c.batch_size() < n.sequence_length())
    k.Fail("batch_size", "is smaller than network.sequence_length (" +
                             std::to_string(n.sequence_length()) +
                             "): a minibatch holds whole sequences");
  // SAC samples each batch from its replay buffer (of whole sequences, when recurrent): a
  // buffer smaller than a batch never holds one, and SAC would never update.
  if (c.algorithm() == SAC && c.buffer_size() < c.batch_size())
    k.Fail("buffer_size", "is smaller than batch_size (" + std::to_string(c.batch_size()) +
                              "): the replay buffer would never hold a batch");
  k.InRange("network.init_log_std", n.init_log_std(), -5, 2);
  const PpoParams& p = c.ppo();
  k.InRange("ppo.clip", p.clip(), 1e-4, 1);
  k.InRange("ppo.entropy_coef", p.entropy_coef(), 0, 1);
  k.InRange("ppo.lambda", p.lambda(), 0, 1);
  k.InRange("ppo.gamma", p.gamma(), 0, 1);
  k.InRange("ppo.value_coef", p.value_coef(), 0, 100);
  k.InRange("ppo.epochs", p.epochs(), 1, 100);
  k.Positive("ppo.kl_threshold", p.kl_threshold());
  k.InRange("ppo.rollback_alpha", p.rollback_alpha(), 0, 1000);
  k.InRange("ppo.bound_coef", p.bound_coef(), 0, 100);
  const SacParams& s = c.sac();
  k.InRange("sac.tau", s.tau(), 1e-6, 1);
  k.Positive("sac.init_entropy_coef", s.init_entropy_coef());
  k.InRange("sac.steps_per_update", s.steps_per_update(), 1, 1000000);
  k.InRange("sac.updates_per_step", s.updates_per_step(), 1, 1000);
  k.InRange("sac.buffer_init_steps", s.buffer_init_steps(), 0, 1e9);
  k.InRange("sac.gamma", s.gamma(), 0, 1);
  k.Positive("total_steps", c.total_steps());
  k.InRange("time_horizon", c.time_horizon(), 1, 100000);
  k.InRange("batch_size", c.batch_size(), 1, 1 << 20);
  k.InRange("buffer_size", c.buffer_size(), 1, 1 << 26);
  if (c.algorithm() != SAC && c.batch_size() > c.buffer_size())
    k.Fail("batch_size", "exceeds buffer_size (" + std::to_string(c.buffer_size()) + ")");
  k.Positive("learning_rate", c.learning_rate());
  k.InRange("learning_rate", c.learning_rate(), 0, 1);
  k.Positive("max_grad_norm", c.max_grad_norm());
  k.InRange("max_policy_lag", c.max_policy_lag(), 0, 1000);
  k.InRange("envs_per_actor", c.envs_per_actor(), 1, 1024);
  k.InRange("checkpoint_every", c.checkpoint_every(), 1, 1 << 30);
  k.InRange("keep_checkpoints", c.keep_checkpoints(), 1, 1000);
}

}  // namespace swarm
