// Replay file bytes as swarm_replay reads them.
#include "fuzz/fuzz.h"
#include "tools/replay.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  swarm::fuzz::Bytes in(data, size);
  try {
    (void)swarm::ParseReplay("fuzz.pb", in.Rest());
  } catch (const std::runtime_error&) {
  }
  return 0;
}
