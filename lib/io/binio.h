// Little-endian encoding of fixed-size fields, independent of the host's byte order.
#pragma once
#include <cstdint>
#include <cstring>
#include <vector>

namespace vp::le {

inline void put_u16(unsigned char *p, uint16_t v) {
    p[0] = uint8_t(v);
    p[1] = uint8_t(v >> 8);
}
inline void put_u32(unsigned char *p, uint32_t v) {
    for (int i = 0; i < 4; ++i) p[i] = uint8_t(v >> (8 * i));
}
inline void put_u64(unsigned char *p, uint64_t v) {
    for (int i = 0; i < 8; ++i) p[i] = uint8_t(v >> (8 * i));
}
inline void put_f32(unsigned char *p, float f) {
    uint32_t v;
    std::memcpy(&v, &f, 4);
    put_u32(p, v);
}
inline uint16_t get_u16(const unsigned char *p) { return uint16_t(p[0] | p[1] << 8); }
inline uint32_t get_u32(const unsigned char *p) {
    return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}
inline uint64_t get_u64(const unsigned char *p) {
    return uint64_t(get_u32(p)) | uint64_t(get_u32(p + 4)) << 32;
}
inline float get_f32(const unsigned char *p) {
    uint32_t v = get_u32(p);
    float f;
    std::memcpy(&f, &v, 4);
    return f;
}

}  // namespace vp::le
