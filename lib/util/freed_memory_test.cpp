#include "util/freed_memory.h"

#include <sys/resource.h>

#include <cstdlib>
#include <cstring>

#include <gtest/gtest.h>

namespace vp {
namespace {

[[maybe_unused]] long minor_faults() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return u.ru_minflt;
}

#if defined(__SANITIZE_ADDRESS__)
#define VP_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VP_UNDER_ASAN 1
#endif
#endif

// Big buffers allocated, written and freed over and over (the E-step's sums every iteration)
// fault their pages in once, not every round: glibc keeps them instead of handing them back
// to the kernel. Three blocks of 24 MiB a round: with glibc's defaults the first free unmaps
// them (above the mmap threshold), and once they come from the heap its freed top beyond the
// top pad (64 MiB) is trimmed; either way later rounds fault pages in again.
TEST(FreedMemory, BuffersFreedAndAllocatedAgainFaultTheirPagesInOnce) {
#if !defined(__GLIBC__) || defined(VP_UNDER_ASAN)
    GTEST_SKIP() << "glibc's own malloc only (ASan replaces it)";
#else
    keep_freed_memory();
    constexpr size_t kBytes = size_t(24) << 20, kBlocks = 3, kPages = kBlocks * kBytes / 4096;
    long later = 0;
    for (int round = 0; round < 3; ++round) {
        const long before = minor_faults();
        char *p[kBlocks];
        for (char *&b : p) {
            b = static_cast<char *>(std::malloc(kBytes));
            ASSERT_NE(b, nullptr);
            std::memset(b, round + 1, kBytes);
            asm volatile("" : : "r"(b) : "memory");  // or the compiler drops malloc, memset and free
        }
        for (char *b : p) std::free(b);
        if (round > 0) later += minor_faults() - before;
    }
    EXPECT_LT(later, long(kPages / 20));  // both later rounds together, against one round's pages
#endif
}

}  // namespace
}  // namespace vp
