#include "util/fast_exp.h"

#include <cfloat>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "util/rng.h"

namespace vp {
namespace {

// Relative error in units of DBL_EPSILON (an ulp is 1 to 2 of them); a ratio, so that it stays
// exact where an earlier test left the thread flushing denormals (Embree's FTZ/DAZ).
double ulps(double got, double want) { return std::fabs(got / want - 1) / DBL_EPSILON; }

TEST(FastExp, MatchesLibm) {
    Rng rng(7, 0);
    double worst = 0;
    for (int i = 0; i < 1000000; ++i) {
        // Half the draws in the E-step's window [-8, 0], half over the whole range.
        const double x = i % 2 ? -8 * rng.uniform() : -708 * rng.uniform();
        worst = std::max(worst, ulps(exp_nonpositive(x), std::exp(x)));
    }
    EXPECT_LE(worst, 1.0);
    // Where the range reduction changes k, and the ends.
    for (double x : {0.0, -0.0, -1e-300, -0.34657359027997264, -0.3465735902799727, -0.6931471805599453, -1.0,
                     -20.0, -707.9})
        EXPECT_LE(ulps(exp_nonpositive(x), std::exp(x)), 2.0) << x;
    EXPECT_EQ(exp_nonpositive(0.0), 1.0);
    EXPECT_EQ(exp_nonpositive(-708.5), 0.0);
    EXPECT_EQ(exp_nonpositive(-std::numeric_limits<double>::infinity()), 0.0);
}

}  // namespace
}  // namespace vp
