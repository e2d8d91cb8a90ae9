#include "tree/integrals.h"
#include "util/test_draws.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <vector>

using namespace vp;

namespace {
// Adaptive Simpson on [a, b] with the absolute tolerance tol.
double simpson(const std::function<double(double)> &f, double a, double b, double fa, double fm, double fb,
               double whole, double tol, int depth) {
    double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
    double flm = f(lm), frm = f(rm);
    double left = (m - a) / 6 * (fa + 4 * flm + fm), right = (b - m) / 6 * (fm + 4 * frm + fb);
    if (depth <= 0 || std::fabs(left + right - whole) <= 15 * tol)
        return left + right + (left + right - whole) / 15;
    return simpson(f, a, m, fa, flm, fm, left, tol / 2, depth - 1) +
           simpson(f, m, b, fm, frm, fb, right, tol / 2, depth - 1);
}
double adaptive(const std::function<double(double)> &f, double a, double b, double tol) {
    double fa = f(a), fb = f(b), fm = f(0.5 * (a + b));
    return simpson(f, a, b, fa, fm, fb, (b - a) / 6 * (fa + 4 * fm + fb), tol, 50);
}

// The integrand evaluated directly from the covariance (Cholesky), independent of the
// closed form's quadratic.
struct Direct {
    glm::dvec3 mean, o, d;
    Sym3 cov;
    double sigma;
    double operator()(double t) const {
        Cholesky c(cov);
        glm::dvec3 x = o + t * d - mean;
        return std::exp(-sigma * t - 0.5 * c.mahalanobis2(x) - 1.5 * std::log(2 * M_PI) - 0.5 * c.log_det());
    }
};

// Quadrature with breakpoints around the integrand's peak, so a very thin Gaussian is not
// stepped over; the tail beyond 60 widths (or the integrand's exp(-1800)) is dropped.
double quadrature(const Direct &f, double t0, double t1) {
    Cholesky c(f.cov);
    Sym3 p = c.inverse();
    double a = p.quad(f.d);
    double tc = glm::dot(f.mean - f.o, p.mul(f.d)) / a;
    double peak = tc - f.sigma / a, w = 1 / std::sqrt(a);
    double hi = std::isinf(t1) ? std::max(t0, peak) + 60 * w + (f.sigma > 0 ? 60 / f.sigma : 0) : t1;
    std::vector<double> cuts = {t0, hi};
    for (double k : {-30.0, -8.0, -3.0, -1.0, 0.0, 1.0, 3.0, 8.0, 30.0}) {
        double t = peak + k * w;
        if (t > t0 && t < hi) cuts.push_back(t);
    }
    std::sort(cuts.begin(), cuts.end());
    // Tolerance relative to the largest integrand value in the segment.
    double fmax = 0;
    for (double t : cuts) fmax = std::max(fmax, f(t));
    double pk = std::clamp(peak, t0, hi);
    fmax = std::max(fmax, f(pk));
    double sum = 0;
    for (size_t i = 0; i + 1 < cuts.size(); ++i)
        sum += adaptive(f, cuts[i], cuts[i + 1], 1e-14 * fmax * (hi - t0) + 1e-300);
    return sum;
}

Sym3 random_cov(std::mt19937_64 &rng, double lo_eig, double hi_eig) {
    std::uniform_real_distribution<double> u(-1, 1);
    dmat3 a = draw_dmat3([&] { return u(rng); });
    // Random rotation from Gram-Schmidt, random eigenvalues on a log scale.
    glm::dvec3 c0 = glm::normalize(a[0]);
    glm::dvec3 c1 = glm::normalize(a[1] - glm::dot(a[1], c0) * c0);
    glm::dvec3 c2 = glm::cross(c0, c1);
    std::uniform_real_distribution<double> le(std::log(lo_eig), std::log(hi_eig));
    dmat3 r(c0, c1, c2);
    dmat3 l(0.0);
    for (int i = 0; i < 3; ++i) l[i][i] = std::exp(le(rng));
    return Sym3::from_mat(r * l * glm::transpose(r));
}

double closed(const Direct &f, double t0, double t1) {
    RayGaussian g;
    EXPECT_TRUE(g.prepare(f.mean, f.cov));
    return segment_integral(g, ray_quadratic(g, f.o, f.d), f.sigma, t0, t1);
}

Direct random_case(std::mt19937_64 &rng, double lo_eig, double hi_eig, double sigma) {
    std::uniform_real_distribution<double> u(-1, 1);
    Direct f;
    f.cov = random_cov(rng, lo_eig, hi_eig);
    f.mean = draw_vec3([&] { return u(rng); });
    f.o = draw_vec3([&] { return u(rng); }) * 3.0;
    // Aim near the mean so the integral is not negligible.
    f.d = glm::normalize(f.mean + 0.3 * draw_vec3([&] { return u(rng); }) - f.o);
    f.sigma = sigma;
    return f;
}

double peak_t(const Direct &f) {
    Sym3 p = Cholesky(f.cov).inverse();
    double a = p.quad(f.d);
    return glm::dot(f.mean - f.o, p.mul(f.d)) / a - f.sigma / a;
}
}  // namespace

TEST(Integrals, ErfcxMatchesDefinition) {
    for (double x : {-3.0, -0.5, 0.0, 0.1, 1.0, 5.0, 20.0})
        EXPECT_NEAR(erfcx(x), std::exp(x * x) * std::erfc(x), 1e-13 * std::exp(x * x) * std::erfc(x));
    // Where the definition underflows, erfcx(x) ~ 1/(x sqrt(pi)).
    EXPECT_NEAR(erfcx(1e4) * 1e4 * std::sqrt(M_PI), 1.0, 1e-8);
}

TEST(Integrals, PeakInsideSegmentMatchesQuadrature) {
    std::mt19937_64 rng(11);
    for (double sigma : {0.0, 0.3, 2.0}) {
        for (int i = 0; i < 30; ++i) {
            Direct f = random_case(rng, 0.01, 1.0, sigma);
            double tp = peak_t(f);
            double t0 = std::max(0.0, tp - 1.0), t1 = tp + 0.7;
            if (t1 <= t0) continue;
            double q = quadrature(f, t0, t1), c = closed(f, t0, t1);
            EXPECT_NEAR(c, q, 1e-9 * q) << "sigma " << sigma << " case " << i;
        }
    }
}

TEST(Integrals, PeakFarBeforeAndAfterTheSegment) {
    std::mt19937_64 rng(12);
    int checked = 0;  // cases with the peak after the segment (the origin must be before it)
    for (double sigma : {0.0, 0.5}) {
        for (int i = 0; i < 20; ++i) {
            Direct f = random_case(rng, 0.001, 0.05, sigma);
            Sym3 p = Cholesky(f.cov).inverse();
            double w = 1 / std::sqrt(p.quad(f.d));  // the integrand's width along the ray
            double tp = peak_t(f);
            // Segment starting 6 and 20 widths after the peak (values down to e^-200).
            // Short segments too: there the tail term carries most of the value.
            for (double k : {1.5, 6.0, 20.0})
                for (double len : {0.05, 5.0}) {
                    double t0 = tp + k * w, t1 = t0 + len * w;
                    if (t0 < 0) continue;
                    double q = quadrature(f, t0, t1), c = closed(f, t0, t1);
                    ASSERT_GT(q, 0);
                    EXPECT_NEAR(c / q, 1.0, 1e-8) << "after, k=" << k << " case " << i;
                }
            // Segment ending before the peak.
            for (double k : {1.5, 6.0, 20.0})
                for (double len : {0.05, 5.0}) {
                    double t1 = tp - k * w, t0 = std::max(0.0, t1 - len * w);
                    if (t1 <= t0) continue;
                    double q = quadrature(f, t0, t1), c = closed(f, t0, t1);
                    ASSERT_GT(q, 0);
                    EXPECT_NEAR(c / q, 1.0, 1e-8) << "before, k=" << k << " case " << i;
                    ++checked;
                }
        }
    }
    EXPECT_GT(checked, 40);
}

TEST(Integrals, NaiveFormCancelsWhereStableFormDoesNot) {
    // Far from the peak, erf(u1) - erf(u0) is the difference of two numbers near 1: the
    // naive closed form loses every digit that the erfcx form keeps.
    Direct f;
    f.mean = glm::dvec3(0.0);
    f.cov = Sym3::identity(0.01);
    f.o = glm::dvec3(0.05, 0, -1);
    f.d = glm::dvec3(0, 0, 1);
    f.sigma = 0;
    double t0 = 1.9, t1 = 2.2;  // 9 to 12 standard deviations past the mean
    double q = quadrature(f, t0, t1), c = closed(f, t0, t1);
    EXPECT_NEAR(c / q, 1.0, 1e-9);
    double s = 0.1 * std::sqrt(2.0);
    double naive =
        std::exp(-0.5 * 0.25) / (2 * M_PI * 0.01) * 0.5 * (std::erf((t1 - 1) / s) - std::erf((t0 - 1) / s));
    EXPECT_GT(std::fabs(naive / q - 1.0), 1e-3);
}

TEST(Integrals, ZeroExtinctionWholeLineIsTheMarginal) {
    std::mt19937_64 rng(13);
    for (int i = 0; i < 50; ++i) {
        Direct f = random_case(rng, 0.01, 1.0, 0.0);
        // Put the origin far behind so [0, inf) covers the whole Gaussian.
        f.o = f.mean - 40.0 * f.d + 0.2 * glm::dvec3(0.3, -0.1, 0.2);
        // The 2D marginal on the plane normal to d at the line's crossing point.
        glm::dvec3 e1 = glm::normalize(
            glm::cross(f.d, std::fabs(f.d.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0)));
        glm::dvec3 e2 = glm::cross(f.d, e1);
        dmat3 sm = f.cov.mat();
        double s11 = glm::dot(e1, sm * e1), s12 = glm::dot(e1, sm * e2), s22 = glm::dot(e2, sm * e2);
        double det = s11 * s22 - s12 * s12;
        glm::dvec3 off = f.o - f.mean;
        double r1 = glm::dot(off, e1), r2 = glm::dot(off, e2);
        double m2 = (s22 * r1 * r1 - 2 * s12 * r1 * r2 + s11 * r2 * r2) / det;
        double marginal = std::exp(-0.5 * m2) / (2 * M_PI * std::sqrt(det));
        double c = closed(f, 0.0, std::numeric_limits<double>::infinity());
        EXPECT_NEAR(c, marginal, 1e-10 * marginal) << i;
        // The bound of docs/method.md §10.4 holds and is attained along the major axis only.
        EXPECT_LE(c, std::exp(-0.5 * m2) * line_integral_peak_bound(f.cov) * (1 + 1e-12));
    }
}

TEST(Integrals, InfiniteSegmentWithExtinctionMatchesQuadrature) {
    std::mt19937_64 rng(14);
    for (int i = 0; i < 20; ++i) {
        Direct f = random_case(rng, 0.01, 0.5, 0.8);
        double t0 = 0.0;
        double q = quadrature(f, t0, std::numeric_limits<double>::infinity());
        double c = closed(f, t0, std::numeric_limits<double>::infinity());
        EXPECT_NEAR(c, q, 1e-9 * q) << i;
    }
}

TEST(Integrals, VeryThinCovariances) {
    std::mt19937_64 rng(15);
    // Eigenvalues spanning 1e-10 .. 1: sheets and needles at random orientations.
    for (int i = 0; i < 40; ++i) {
        Direct f = random_case(rng, 1e-10, 1.0, i % 2 ? 0.0 : 1.5);
        double tp = peak_t(f);
        double t0 = std::max(0.0, tp - 0.5), t1 = tp + 0.5;
        if (t1 <= t0) continue;
        double q = quadrature(f, t0, t1), c = closed(f, t0, t1);
        if (q < 1e-250) continue;
        EXPECT_NEAR(c / q, 1.0, 1e-7) << i;
    }
    // A needle along the ray: its whole mass in a 1e-5 wide window.
    Direct f;
    f.mean = glm::dvec3(0, 0, 2);
    f.cov = {1e-6, 0, 0, 1e-6, 0, 1e-10};
    f.o = glm::dvec3(1e-4, 0, 0);
    f.d = glm::dvec3(0, 0, 1);
    f.sigma = 0.25;
    double q = quadrature(f, 0, 5), c = closed(f, 0, 5);
    EXPECT_NEAR(c / q, 1.0, 1e-9);
}

TEST(Integrals, RgbChannelsAreIndependent) {
    std::mt19937_64 rng(16);
    Direct f = random_case(rng, 0.05, 0.5, 0.0);
    RayGaussian g;
    ASSERT_TRUE(g.prepare(f.mean, f.cov));
    RayQuadratic q = ray_quadratic(g, f.o, f.d);
    glm::dvec3 sig(0.1, 0.7, 0.1);
    glm::dvec3 r = segment_integral_rgb(g, q, sig, 0.5, 4.0);
    for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(r[c], segment_integral(g, q, sig[c], 0.5, 4.0));
    EXPECT_GT(r.x, r.y);
}

TEST(Integrals, EmptyAndReversedSegmentsAreZero) {
    RayGaussian g;
    ASSERT_TRUE(g.prepare(glm::dvec3(0.0), Sym3::identity()));
    RayQuadratic q = ray_quadratic(g, glm::dvec3(0, 0, -3), glm::dvec3(0, 0, 1));
    EXPECT_EQ(segment_integral(g, q, 0.1, 2.0, 2.0), 0.0);
    EXPECT_EQ(segment_integral(g, q, 0.1, 3.0, 2.0), 0.0);
    EXPECT_FALSE(g.prepare(glm::dvec3(0.0), Sym3{1, 2, 0, 1, 0, 1}));
}

// Inner LOD nodes are wide Gaussians in media where sigma_t times the width reaches 40 and
// more: the peak of exp(-sigma t) N lies far before the segment, where exp(log_peak) alone
// overflows and erfc(u0) underflows. (Issue 19, bug 1: the decreasing branch written as
// exp(log_peak) (erfc(u0) - erfc(u1)) gives inf or NaN here and agrees everywhere else.)
TEST(Integrals, WideGaussianInAThickMediumStaysFinite) {
    Direct f;
    f.mean = glm::dvec3(0.0);
    f.cov = Sym3::identity(1.0);
    f.o = glm::dvec3(0.0);
    f.d = glm::dvec3(1, 0, 0);
    f.sigma = 40;
    double v = closed(f, 0.0, 1.0);
    ASSERT_TRUE(std::isfinite(v));
    EXPECT_NEAR(v, 1.58635066e-3, 1e-8);  // midpoint rule, 2e5 steps
    EXPECT_NEAR(v, quadrature(f, 0.0, 1.0), 1e-9 * v);
    // Widths 0.5 .. 4 in media of optical depth per width 40 .. 400, finite and infinite ends.
    std::mt19937_64 rng(19);
    for (double width : {0.5, 1.0, 2.0, 4.0})
        for (double depth : {40.0, 120.0, 400.0}) {
            Direct g = random_case(rng, width * width, width * width * 1.5, depth / width);
            g.o = g.mean - 0.2 * width * g.d;  // start just before the mean
            for (double t1 : {width, 10 * width, std::numeric_limits<double>::infinity()}) {
                double c = closed(g, 0.0, t1), q = quadrature(g, 0.0, t1);
                SCOPED_TRACE(testing::Message() << "width " << width << " depth " << depth << " t1 " << t1);
                ASSERT_TRUE(std::isfinite(c));
                EXPECT_GT(c, 0.0);
                EXPECT_NEAR(c, q, 1e-8 * q);
            }
        }
}
