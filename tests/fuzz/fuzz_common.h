// libFuzzer harness support: the first input byte chooses whether the reader sees a known
// length (a regular file) or not (a pipe), so both validation paths are fuzzed.
#pragma once
#include <cstddef>
#include <cstdint>

#include "io/format_common.h"

template <class F>
int fuzz_reader(const uint8_t *data, size_t size, F &&read) {
    if (size == 0) return 0;
    bool known = data[0] & 1;
    vp::InputStream in(data + 1, size - 1, "fuzz", known);
    try {
        read(in);
    } catch (const vp::Error &) {
        // Rejection with a message is the expected outcome for bad input; crashes, leaks,
        // hangs and undefined behaviour are what the fuzzer looks for.
    }
    return 0;
}
