#include "util/erfcx.h"

#include <cfloat>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "util/rng.h"

namespace vp {
namespace {

// In long double (x87's 64-bit mantissa: 11 bits beyond double), whose exponent range holds
// erfc(x) down to 1e-4900: the definition itself is the reference up to x = 100.
long double erfcx_reference(double x) {
    const long double l = x;
    return std::exp(l * l) * std::erfc(l);
}
double rel(double got, long double want) { return double(std::fabs((got - want) / want)); }

TEST(Erfcx, MatchesTheDefinition) {
    Rng rng(3, 0);
    double worst = 0;
    for (int i = 0; i < 200000; ++i) {
        // Half where the renderer lives (a few units), half log-uniform over the table and the
        // continued fraction.
        const double x =
            i % 2 ? 8 * rng.uniform() : std::exp(std::log(1e-6) + std::log(1e2 / 1e-6) * rng.uniform());
        worst = std::max(worst, rel(erfcx_nonnegative(x), erfcx_reference(x)));
    }
    EXPECT_LE(worst, 4 * DBL_EPSILON);
    // The ends of the table's intervals (x = 256 / k - 4), the switch to the fraction at 50.
    for (int k = 1; k <= 64; ++k) {
        const double x = 256.0 / k - 4;
        for (double e : {-1e-12, 0.0, 1e-12}) {
            if (x + e < 0 || x + e > 100) continue;
            EXPECT_LE(rel(erfcx_nonnegative(x + e), erfcx_reference(x + e)), 4 * DBL_EPSILON) << x + e;
        }
    }
    for (double x : {0.0, 49.999999, 50.0, 50.000001, 75.0, 100.0})
        EXPECT_LE(rel(erfcx_nonnegative(x), erfcx_reference(x)), 4 * DBL_EPSILON) << x;
    EXPECT_EQ(erfcx_nonnegative(0.0), 1.0);
}

TEST(Erfcx, FollowsTheAsymptoticSeriesFarOut) {
    // 1 / (x sqrt(pi)) (1 - 1/(2x^2) + 3/(4x^4) - 15/(8x^6) + 105/(16x^8)): the next term is
    // below 1e-18 beyond x = 100.
    for (double x : {1e2, 1e3, 1e5, 4.9e7, 5.1e7, 1e10, 1e300}) {
        const double y = 1 / (x * x);
        const double want =
            0.56418958354775628695 / x * (1 - y / 2 * (1 - 1.5 * y * (1 - 2.5 * y * (1 - 3.5 * y))));
        EXPECT_LE(std::fabs(erfcx_nonnegative(x) / want - 1), 2 * DBL_EPSILON) << x;
    }
    EXPECT_EQ(erfcx_nonnegative(std::numeric_limits<double>::infinity()), 0.0);
    // Outside the domain: a NaN, not a read outside the table.
    EXPECT_TRUE(std::isnan(erfcx_nonnegative(std::numeric_limits<double>::quiet_NaN())));
    EXPECT_TRUE(std::isnan(erfcx_nonnegative(-1.0)));
    EXPECT_TRUE(std::isnan(erfcx_nonnegative(-10.0)));
}

TEST(Erfcx, ErfcMatchesTheDefinition) {
    Rng rng(5, 0);
    double worst = 0;
    for (int i = 0; i < 200000; ++i) {
        const double x = 6 * rng.uniform();  // the renderer's range: erfc(6) is below an ulp of 2
        worst = std::max(worst, rel(erfc_nonnegative(x), std::erfc(static_cast<long double>(x))));
    }
    EXPECT_LE(worst, 6 * DBL_EPSILON);  // erfcx's error, exp's ulp and the product's
    EXPECT_EQ(erfc_nonnegative(0.0), 1.0);
    EXPECT_LE(rel(erfc_nonnegative(26.0), std::erfc(26.0L)), 8 * DBL_EPSILON);
}

}  // namespace
}  // namespace vp
