#include "common/nn/schedule.h"

#include <algorithm>

namespace swarm::nn {

float ScheduledRate(Schedule schedule, float base, int64_t step, int64_t total, float floor) {
  switch (schedule) {
    case Schedule::kConstant:
      return base;
    case Schedule::kLinear:
      if (total <= 0) return base;
      floor = std::min(floor, base);
      return static_cast<float>(
          floor + (base - floor) *
                      std::max(0.0, 1.0 - static_cast<double>(step) / static_cast<double>(total)));
  }
  return base;
}

}  // namespace swarm::nn
