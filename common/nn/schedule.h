// Learning-rate schedules.
#pragma once

#include <cstdint>

namespace swarm::nn {

enum class Schedule { kConstant, kLinear };

// kConstant: base. kLinear: base * max(0, 1 - step / total), decaying to 0 at step total
// (base when total <= 0).
float ScheduledRate(Schedule schedule, float base, int64_t step, int64_t total);

}  // namespace swarm::nn
