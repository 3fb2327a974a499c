#include "common/allocator.h"

#include <cstdlib>  // defines __GLIBC__ with glibc
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace swarm {

void KeepLargeBlocks() {
#if defined(__GLIBC__)
  // Blocks under 32 MiB (glibc's largest threshold on 64-bit) come from the heap, a fixed
  // threshold that glibc no longer moves, and a heap keeps up to 512 MiB free at its top
  // before it trims. What is kept was in use at the peak, so the footprint stays below it.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
}

}  // namespace swarm
