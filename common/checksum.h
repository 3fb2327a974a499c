// The checksum of the files we seal (checkpoints, replays): 64-bit FNV-1a over the payload.
// It finds truncation and corruption, not tampering.
#pragma once

#include <cstdint>
#include <string_view>

namespace swarm {

inline uint64_t Fnv1a64(std::string_view bytes) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

}  // namespace swarm
