// Whether this binary runs under a sanitizer whose runtime owns malloc (AddressSanitizer,
// ThreadSanitizer): tests that replace malloc, count its calls or read glibc's statistics
// skip there. GCC defines __SANITIZE_*__, clang answers __has_feature.
#pragma once

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SWARM_SANITIZER_MALLOC 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define SWARM_SANITIZER_MALLOC 1
#endif
#endif
#ifndef SWARM_SANITIZER_MALLOC
#define SWARM_SANITIZER_MALLOC 0
#endif
