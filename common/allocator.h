#pragma once

namespace swarm {

// Makes glibc's malloc keep freed large blocks instead of returning their pages to the
// kernel. Trajectory fragments and DDS samples are hundreds of kB: allocated on one thread
// (Cyclone's receive thread, an actor thread), freed on another. With glibc's defaults each
// such block is mmap'd and unmapped, or trimmed from its thread's arena with madvise, and its
// pages fault in again at the next sample: on the 2-core machine that cost 4/5 of the
// learner's receive throughput (docs/benchmarks.md, "DDS"). Idempotent; a no-op without glibc.
// swarm_learner and swarm_actor run on jemalloc instead (Allocator()), where it changes
// nothing; dds::Participant calls it for dds_bench, bad_publisher and the DDS tests, which
// run on glibc's.
void KeepLargeBlocks();

// The malloc this process runs on: "jemalloc" (linked into swarm_learner and swarm_actor,
// whose RSS glibc let grow with fragmentation over an hour: docs/reliability.md, "Soak"),
// "sanitizer" (ASan's or TSan's), "glibc" or "other".
const char* Allocator();

}  // namespace swarm
