#pragma once

namespace swarm {

// Makes glibc's malloc keep freed large blocks instead of returning their pages to the
// kernel. Trajectory fragments and DDS samples are hundreds of kB: allocated on one thread
// (Cyclone's receive thread, an actor thread), freed on another. With glibc's defaults each
// such block is mmap'd and unmapped, or trimmed from its thread's arena with madvise, and its
// pages fault in again at the next sample: on the 2-core machine that cost 4/5 of the
// learner's receive throughput (docs/benchmarks.md, "DDS"). Idempotent; a no-op without glibc.
void KeepLargeBlocks();

}  // namespace swarm
