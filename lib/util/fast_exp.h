// exp(x) for x <= 0, inline and branch-free, for the E-step's responsibilities (docs/method.md
// §5.2), where libm's exp was a sixth of the fit: one call a kept cell-Gaussian pair. Range
// reduction x = (64 m + j) ln 2 / 64 + r, |r| <= ln 2 / 128, with ln 2 in two parts; e^x =
// 2^m 2^(j/64) e^r, 2^(j/64) from a table of correctly rounded values, e^r by its Taylor series
// to degree 5 (truncation below 4e-17 relative), 2^m from the exponent bits. Within 1 ulp of
// std::exp on [-708, 0] (FastExp.MatchesLibm), and about twice as fast; below -708 it returns
// 0, where exp is subnormal (a responsibility ratio of 1e-308 is none). Plain arithmetic, so the
// same bytes on every run and thread count.
#pragma once
#include <cstdint>
#include <cstring>

namespace vp {

namespace detail {
// 2^(j/64), j = 0..63.
inline constexpr double kExp2Sixtyfourths[64] = {
    0x1.0000000000000p+0, 0x1.02c9a3e778061p+0, 0x1.059b0d3158574p+0, 0x1.0874518759bc8p+0,
    0x1.0b5586cf9890fp+0, 0x1.0e3ec32d3d1a2p+0, 0x1.11301d0125b51p+0, 0x1.1429aaea92de0p+0,
    0x1.172b83c7d517bp+0, 0x1.1a35beb6fcb75p+0, 0x1.1d4873168b9aap+0, 0x1.2063b88628cd6p+0,
    0x1.2387a6e756238p+0, 0x1.26b4565e27cddp+0, 0x1.29e9df51fdee1p+0, 0x1.2d285a6e4030bp+0,
    0x1.306fe0a31b715p+0, 0x1.33c08b26416ffp+0, 0x1.371a7373aa9cbp+0, 0x1.3a7db34e59ff7p+0,
    0x1.3dea64c123422p+0, 0x1.4160a21f72e2ap+0, 0x1.44e086061892dp+0, 0x1.486a2b5c13cd0p+0,
    0x1.4bfdad5362a27p+0, 0x1.4f9b2769d2ca7p+0, 0x1.5342b569d4f82p+0, 0x1.56f4736b527dap+0,
    0x1.5ab07dd485429p+0, 0x1.5e76f15ad2148p+0, 0x1.6247eb03a5585p+0, 0x1.6623882552225p+0,
    0x1.6a09e667f3bcdp+0, 0x1.6dfb23c651a2fp+0, 0x1.71f75e8ec5f74p+0, 0x1.75feb564267c9p+0,
    0x1.7a11473eb0187p+0, 0x1.7e2f336cf4e62p+0, 0x1.82589994cce13p+0, 0x1.868d99b4492edp+0,
    0x1.8ace5422aa0dbp+0, 0x1.8f1ae99157736p+0, 0x1.93737b0cdc5e5p+0, 0x1.97d829fde4e50p+0,
    0x1.9c49182a3f090p+0, 0x1.a0c667b5de565p+0, 0x1.a5503b23e255dp+0, 0x1.a9e6b5579fdbfp+0,
    0x1.ae89f995ad3adp+0, 0x1.b33a2b84f15fbp+0, 0x1.b7f76f2fb5e47p+0, 0x1.bcc1e904bc1d2p+0,
    0x1.c199bdd85529cp+0, 0x1.c67f12e57d14bp+0, 0x1.cb720dcef9069p+0, 0x1.d072d4a07897cp+0,
    0x1.d5818dcfba487p+0, 0x1.da9e603db3285p+0, 0x1.dfc97337b9b5fp+0, 0x1.e502ee78b3ff6p+0,
    0x1.ea4afa2a490dap+0, 0x1.efa1bee615a27p+0, 0x1.f50765b6e4540p+0, 0x1.fa7c1819e90d8p+0,
};
}  // namespace detail

inline double exp_nonpositive(double x) {
    constexpr double k64Log2e = 64 * 1.4426950408889634;
    constexpr double kLn2Hi = 6.93147180369123816490e-01 / 64, kLn2Lo = 1.90821492927058770002e-10 / 64;
    constexpr double kShift = 6755399441055744.0;  // 1.5 · 2^52: adding it rounds to an integer
    const bool zero = !(x >= -708.0);              // NaN too: callers never pass one
    const double xc = zero ? 0.0 : x;
    const double t = xc * k64Log2e + kShift;
    const double k = t - kShift;
    const double r = (xc - k * kLn2Hi) - k * kLn2Lo;
    int64_t n;  // k as an integer: the low mantissa bits of t
    std::memcpy(&n, &t, sizeof n);
    n -= int64_t(0x4338000000000000);  // the bits of kShift
    const double r2 = r * r;
    const double q = r + r2 * (0.5 + r * (1.0 / 6) + r2 * (1.0 / 24 + r * (1.0 / 120)));  // e^r − 1
    const int64_t e = ((n >> 6) + 1023) << 52;  // n >> 6 rounds towards -inf: m
    double scale;
    std::memcpy(&scale, &e, sizeof scale);
    const double c = detail::kExp2Sixtyfourths[n & 63];
    return zero ? 0.0 : (c + c * q) * scale;  // c + c q, not c (1 + q): one rounding less
}

}  // namespace vp
