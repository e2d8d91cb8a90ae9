// CRC-32 (ISO-HDLC, the zlib/PNG polynomial 0xEDB88320), so that any reader can check our
// files with zlib.crc32 or binascii.crc32. Computed by zlib's crc32().
#pragma once
#include <cstddef>
#include <cstdint>

namespace vp {
// Continue a running CRC: crc32(b, n2, crc32(a, n1)) == crc32(a ++ b).
uint32_t crc32(const void *data, size_t n, uint32_t crc = 0);
}  // namespace vp
