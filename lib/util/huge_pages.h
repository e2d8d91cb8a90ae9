// Transparent huge pages for the few big arrays that are read at random: the fit's kd-tree of
// cells (every E-step visits the cut's nodes scattered over it), the photons it is built from,
// the BRE's photons and kd-tree. With 4 KiB pages each of those reads is a TLB miss and each
// first touch a page fault; Linux backs a region with 2 MiB pages where asked (Debian's default
// THP mode is "madvise"). The gmm-fit of 4M photons, K = 16384: 5.72 → 5.02 CPU s, the same
// bytes (docs/method.md §5.7). Elsewhere, or where the kernel refuses, this does nothing.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace vp {

// Below this a region may hold no aligned 2 MiB page, and gains little if it does.
constexpr size_t kHugePageMinBytes = size_t(4) << 20;

// Asks for huge pages over the whole pages inside [p, p + bytes), before they are touched.
inline void advise_huge_pages(const void *p, size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (bytes < kHugePageMinBytes) return;
    constexpr uintptr_t kPage = 4096;
    const uintptr_t a = (uintptr_t(p) + kPage - 1) & ~(kPage - 1), e = (uintptr_t(p) + bytes) & ~(kPage - 1);
    if (e > a) madvise(reinterpret_cast<void *>(a), e - a, MADV_HUGEPAGE);  // advice only: errors ignored
#else
    (void)p;
    (void)bytes;
#endif
}

// v.reserve(n), the new storage advised as above.
template <class T>
void reserve_huge(std::vector<T> &v, size_t n) {
    v.reserve(n);
    advise_huge_pages(v.data(), v.capacity() * sizeof(T));
}
// v.assign(n, x) into storage advised as above.
template <class T>
void assign_huge(std::vector<T> &v, size_t n, const T &x = T()) {
    v.clear();
    reserve_huge(v, n);
    v.assign(n, x);
}

}  // namespace vp
