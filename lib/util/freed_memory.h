// Keeping freed memory mapped. glibc hands large blocks back to the kernel when they are freed
// (each block above the mmap threshold, and the heap's top above the trim threshold), and the
// next allocation of that size page-faults all of it in again, zeroed. On the machines this
// project is measured on a fault costs about 10 µs per 4 KiB page, so a program that allocates
// and frees big buffers in a loop pays for its memory again and again:
//  * gmm-fit: the E-step's per-chunk sums of every iteration, the photon reader's batches:
//    forward-fog's 4M photons at K = 16384 took 212 000 faults, 34 000 with this, and a
//    quarter less CPU (docs/method.md §5.7, "Freed memory kept");
//  * gmm-splat on llvmpipe: its binned scene, tens of MB at 64K splats, every frame (8700
//    faults a frame, half the frame's CPU time).
// run_tool calls keep_freed_memory() at every tool's start; it raises both thresholds once,
// for the whole process: freed memory stays in the heap for the next allocation, at the cost
// of a resident size that does not shrink after a peak (it is reused, not grown).
#pragma once

#include <cstdlib>  // first: it defines __GLIBC__ on glibc, which the test below needs

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace vp {

inline void keep_freed_memory() {
#if defined(__GLIBC__)
    static const bool done = [] {
        mallopt(M_TRIM_THRESHOLD, 1 << 30);
        mallopt(M_TOP_PAD, 64 << 20);
        mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest on 64-bit systems
        return true;
    }();
    (void)done;
#endif
}

}  // namespace vp
