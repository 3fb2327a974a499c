#include "common/allocator.h"

#include <gtest/gtest.h>
#include <malloc.h>

#include <cstdlib>
#include <cstring>

#include "tests/sanitizers.h"

namespace swarm {
namespace {

// Bytes glibc holds in mmap'd blocks while a block of `bytes` is alive.
size_t MappedWhileHolding(size_t bytes) {
  // volatile: the compiler may not drop the allocation.
  char* volatile p = static_cast<char*>(std::malloc(bytes));
  std::memset(p, 1, bytes);
  const size_t mapped = mallinfo2().hblkhd;
  std::free(p);
  return mapped;
}

TEST(Allocator, LargeBlocksComeFromTheHeapAfterKeepLargeBlocks) {
  if (SWARM_SANITIZER_MALLOC) GTEST_SKIP() << "glibc's statistics: malloc is the sanitizer's";
  const size_t before = mallinfo2().hblkhd, bytes = 1 << 20;
  // glibc's default: a 1 MiB block is mmap'd (and its pages fault in afresh every time).
  ASSERT_GE(MappedWhileHolding(bytes), before + bytes);
  KeepLargeBlocks();
  KeepLargeBlocks();  // idempotent
  EXPECT_LT(MappedWhileHolding(bytes), before + bytes);
  EXPECT_LT(MappedWhileHolding(16 << 20), before + bytes);
}

}  // namespace
}  // namespace swarm
