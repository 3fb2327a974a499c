#include "common/allocator.h"

#include <dlfcn.h>

#include <cstdlib>  // defines __GLIBC__ with glibc
#include <string_view>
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

const char* Allocator() {
  // The library that `malloc` resolves to; a sanitizer's runtime may be linked statically.
  Dl_info info{};
  void* const malloc_address = dlsym(RTLD_DEFAULT, "malloc");
  const std::string_view file =
      malloc_address != nullptr && dladdr(malloc_address, &info) != 0 && info.dli_fname != nullptr
          ? info.dli_fname
          : "";
  if (file.find("libjemalloc") != std::string_view::npos) return "jemalloc";
  if (dlsym(RTLD_DEFAULT, "__sanitizer_get_allocated_size") != nullptr) return "sanitizer";
  if (file.find("libc.so") != std::string_view::npos) return "glibc";
  return "other";
}

}  // namespace swarm
