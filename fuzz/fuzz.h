// Fuzz targets (libFuzzer's LLVMFuzzerTestOneInput), one per kind of outside input
// (docs/reliability.md, "Fuzzing"). Built for libFuzzer with SWARM_FUZZ=ON (clang,
// ./swarm fuzz); built with any compiler as *_inputs, which run the target over files, so that
// ctest replays the seed corpus and every input a fuzzer ever found (fuzz/corpus/TARGET).
// A target must not crash, hang, leak or read out of bounds on any input; a refusal (an
// exception the code documents) is a pass.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace swarm::fuzz {

// Structured values taken from the front of the input, zeros once it is used up.
class Bytes {
 public:
  Bytes(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  template <typename T>
  T Take() {
    T v{};
    const size_t n = std::min(sizeof(T), size_ - at_);
    std::memcpy(&v, data_ + at_, n);
    at_ += n;
    return v;
  }
  // A count in [0, max].
  size_t Count(size_t max) { return Take<uint16_t>() % (max + 1); }
  std::vector<float> Floats(size_t n) {
    std::vector<float> v(n);
    for (float& x : v) x = Take<float>();
    return v;
  }
  std::string Rest() {
    std::string s(reinterpret_cast<const char*>(data_ + at_), size_ - at_);
    at_ = size_;
    return s;
  }

 private:
  const uint8_t* data_;
  size_t size_, at_ = 0;
};

}  // namespace swarm::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);
