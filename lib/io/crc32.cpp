#include "io/crc32.h"

#include <zlib.h>

#include <limits>

namespace vp {

uint32_t crc32(const void *data, size_t n, uint32_t crc) {
    // zlib's length is a uInt (32 bits): a photon file's payload can exceed it, so feed it in
    // pieces; the running value continues across them exactly as across our own calls.
    const Bytef *p = static_cast<const Bytef *>(data);
    constexpr size_t kMaxChunk = std::numeric_limits<uInt>::max() & ~size_t(0xFFFF);
    uLong c = crc;
    while (n > 0) {
        const size_t m = n < kMaxChunk ? n : kMaxChunk;
        c = ::crc32(c, p, uInt(m));
        p += m;
        n -= m;
    }
    return uint32_t(c);
}

}  // namespace vp
