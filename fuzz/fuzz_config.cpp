// Training config text: parsed, checked, and the policy size a RunSpec of it asks for.
#include "common/policy.h"
#include "common/text_proto.h"
#include "fuzz/fuzz.h"
#include "learner/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  swarm::fuzz::Bytes in(data, size);
  swarm::RunSpec spec;
  try {
    const auto file = swarm::TextProtoFile::Parse("fuzz.pbtxt", in.Rest(), &spec.config);
    swarm::ValidateTrainConfig(spec.config, &file);
    spec.obs_size = 121;
    (void)swarm::GaussianPolicy::CountWeights(spec);
  } catch (const swarm::ConfigError&) {
  }
  return 0;
}
