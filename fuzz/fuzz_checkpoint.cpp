// Checkpoint bytes: ParseCheckpoint (what --resume, swarm_sim --policy and swarm_eval read),
// then the policy a controller builds from an accepted one.
#include "fuzz/fuzz.h"
#include "learner/checkpoint.h"
#include "learner/trainer.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  swarm::fuzz::Bytes in(data, size);
  try {
    const swarm::CheckpointState st = swarm::ParseCheckpoint("fuzz.pb", in.Rest());
    (void)swarm::PolicyFromCheckpoint(st);
  } catch (const swarm::CheckpointError&) {
  } catch (const std::invalid_argument&) {  // a network GaussianPolicy cannot build
  }
  return 0;
}
