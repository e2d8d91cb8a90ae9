// Random numbers for Monte Carlo paths: PCG32 (O'Neill 2014) with one independent stream per
// path, keyed by (seed, stream index). A path's random numbers depend only on the seed and
// its index, so outputs are identical whatever the thread count or the order paths run in,
// and the same path index in two frames of an animation draws the same numbers.
#pragma once
#include <cstdint>

namespace vp {

// SplitMix64 finaliser: a bijective 64-bit mixer for deriving keys.
inline uint64_t mix64(uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

class Rng {
public:
    Rng() : Rng(0, 0) {}
    // Both the start state and the PCG increment come from hashes of (seed, stream), so
    // neighbouring stream indices do not give the correlated sequences that consecutive
    // PCG increments alone would.
    Rng(uint64_t seed, uint64_t stream) {
        uint64_t k = mix64(seed ^ mix64(stream + 0x632be59bd9b4e019ull));
        inc_ = (mix64(k ^ stream) << 1) | 1u;
        state_ = 0;
        next_u32();
        state_ += k;
        next_u32();
    }
    uint32_t next_u32() {
        uint64_t old = state_;
        state_ = old * 6364136223846793005ull + inc_;
        uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
        uint32_t rot = uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
    }
    // Uniform in [0, 1) with 53 random bits.
    double uniform() {
        uint64_t hi = next_u32(), lo = next_u32();
        return double(((hi << 32) | lo) >> 11) * 0x1.0p-53;
    }
    // Two draws for a 2D sample, the second one as the first coordinate: the order GCC
    // evaluated f(rng.uniform(), rng.uniform()) in, which every output so far was made with,
    // spelt out so that every compiler draws the same numbers.
    void uniform2(double &u1, double &u2) {
        u2 = uniform();
        u1 = uniform();
    }
    // Uniform in (0, 1]: safe under log().
    double uniform_open0() { return 1.0 - uniform(); }

private:
    uint64_t state_, inc_;
};

}  // namespace vp
