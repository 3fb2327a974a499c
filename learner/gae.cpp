#include "learner/gae.h"

namespace swarm {

void Gae(std::span<const float> rewards, std::span<const float> values,
         std::span<const unsigned char> dones, float gamma, float lambda,
         std::span<float> advantages, std::span<float> returns) {
  float next = 0;
  for (int t = static_cast<int>(rewards.size()) - 1; t >= 0; --t) {
    const float keep = dones[t] ? 0.0f : 1.0f;
    const float delta = rewards[t] + gamma * values[t + 1] * keep - values[t];
    next = delta + gamma * lambda * keep * next;
    advantages[t] = next;
    returns[t] = next + values[t];
  }
}

void GaeTruncated(std::span<const float> rewards, std::span<const float> values,
                  std::span<const unsigned char> dones, std::span<const float> final_values,
                  float gamma, float lambda, std::span<float> advantages,
                  std::span<float> returns) {
  float next = 0;
  for (int t = static_cast<int>(rewards.size()) - 1; t >= 0; --t) {
    const float bootstrap = dones[t] ? final_values[t] : values[t + 1];
    const float keep = dones[t] ? 0.0f : 1.0f;
    const float delta = rewards[t] + gamma * bootstrap - values[t];
    next = delta + gamma * lambda * keep * next;
    advantages[t] = next;
    returns[t] = next + values[t];
  }
}

}  // namespace swarm
