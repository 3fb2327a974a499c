// For scenario tests: what ValidateScenario says about a scenario.
#pragma once

#include <stdexcept>
#include <string>

#include "world/scenario.h"

namespace swarm::testing {

// The message ValidateScenario refuses `s` with; "" when it accepts it.
inline std::string Refusal(const Scenario& s) {
  try {
    ValidateScenario(s, nullptr);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace swarm::testing
