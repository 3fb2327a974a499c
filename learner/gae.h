// Generalised advantage estimation (Schulman et al. 2016) over one stream of steps.
#pragma once

#include <span>

namespace swarm {

// For t = T-1 .. 0: delta_t = r_t + gamma V_{t+1} (1 - done_t) - V_t and
// A_t = delta_t + gamma lambda (1 - done_t) A_{t+1}. `values` has T + 1 entries: the last is
// the bootstrap value of the observation after the final step. done_t means the episode
// ended after step t (nothing is bootstrapped across it). Writes advantages and returns
// (A_t + V_t), each of T entries.
void Gae(std::span<const float> rewards, std::span<const float> values,
         std::span<const unsigned char> dones, float gamma, float lambda,
         std::span<float> advantages, std::span<float> returns);

// The same for episodes cut by a time limit (truncated, not terminated): after a done step
// t the value bootstrapped is final_values[t] (the value of the episode's last observation),
// and advantages still do not flow across the boundary.
void GaeTruncated(std::span<const float> rewards, std::span<const float> values,
                  std::span<const unsigned char> dones, std::span<const float> final_values,
                  float gamma, float lambda, std::span<float> advantages, std::span<float> returns);

}  // namespace swarm
