// Scenario text as a user writes it: parsed, checked, and what the world derives from it.
#include "common/text_proto.h"
#include "fuzz/fuzz.h"
#include "world/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  swarm::fuzz::Bytes in(data, size);
  swarm::Scenario s;
  try {
    const auto file = swarm::TextProtoFile::Parse("fuzz.pbtxt", in.Rest(), &s);
    swarm::ValidateScenario(s, &file);
    swarm::ValidateScenario(swarm::TrainingScenario(s), nullptr);
    (void)swarm::ObservationSize(s);
  } catch (const swarm::ConfigError&) {
  }
  return 0;
}
