// Schedules of the learning rate and of other coefficients that decay with it.
#pragma once

#include <cstdint>

namespace swarm::nn {

enum class Schedule { kConstant, kLinear };

// kConstant: base. kLinear: from base at step 0 to `floor` at step `total` and after
// (floor + (base - floor) * max(0, 1 - step / total); base when total <= 0). A floor above
// base is base: a schedule never raises a value.
float ScheduledRate(Schedule schedule, float base, int64_t step, int64_t total, float floor = 0);

}  // namespace swarm::nn
