// The Henyey-Greenstein phase function: its density, its sampler (the exact inverse of its CDF,
// stable for small |g|) and the directions drawn around a direction of travel.
#include "scene/medium.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace vp {
namespace {

// P(cos theta <= mu) for HG(g), g != 0.
double hg_cdf(double g, double mu) {
    return (1 - g * g) / (2 * g) * (1 / std::sqrt(1 + g * g - 2 * g * mu) - 1 / (1 + g));
}

TEST(Medium, HgDensityIntegratesToOneWithMeanCosineG) {
    for (double g : {-0.9, -0.3, 0.0, 0.5, 0.9, 0.95}) {
        // Midpoint rule in mu = cos theta; the peak at mu = 1 is (1 - g)^2 / 2g wide.
        const int n = 400000;
        double sum = 0, mean = 0;
        for (int i = 0; i < n; ++i) {
            double mu = -1 + (i + 0.5) * 2.0 / n, f = hg_phase(g, mu) * 2 * kPi * 2.0 / n;
            sum += f;
            mean += mu * f;
        }
        EXPECT_NEAR(sum, 1, 1e-4) << "g " << g;
        EXPECT_NEAR(mean, g, 1e-4) << "g " << g;
    }
    EXPECT_EQ(hg_phase(0, 0.3), kIsotropicPhase);
}

TEST(Medium, HgSamplerInvertsTheCdfForEveryG) {
    // Tiny |g| is where the textbook inversion loses every digit. There the CDF formula is no
    // reference either, but HG is uniform in cos theta up to O(g): mu = 1 - 2u + O(g).
    for (double g : {-1e-9, 1e-12, 1e-6})
        for (int i = 0; i <= 100; ++i) {
            double u = i / 100.0;
            EXPECT_NEAR(sample_hg_cos(g, u), 1 - 2 * u, 4 * std::fabs(g) + 1e-15) << "g " << g << " u " << u;
        }
    for (double g : {-0.99, -0.5, -1e-3, 1e-3, 0.2, 0.7, 0.95, 0.999}) {
        for (int i = 0; i <= 100; ++i) {
            double u = i / 100.0, mu = sample_hg_cos(g, u);
            long double lg = g, lmu = mu;
            long double cdf =
                (1 - lg * lg) / (2 * lg) * (1 / std::sqrt(1 + lg * lg - 2 * lg * lmu) - 1 / (1 + lg));
            // d(cdf)/d(mu) = 2 pi f is at most (1 + g) / (1 - g)^2 / 2; scale the tolerance by it.
            double slope = (1 + std::fabs(g)) / (2 * (1 - std::fabs(g)) * (1 - std::fabs(g)));
            // u = 0 draws the forward direction: the sampler inverts the CDF at 1 - u.
            EXPECT_NEAR(double(cdf), 1 - u, 1e-12 * (1 + slope)) << "g " << g << " u " << u;
        }
        EXPECT_NEAR(sample_hg_cos(g, 0), 1.0, 1e-9)
            << g;  // (1e-10 off at g = 0.999, where it is 1e-6 / 1e-6)
        EXPECT_NEAR(sample_hg_cos(g, 1), -1.0, 1e-9) << g;
    }
    EXPECT_EQ(sample_hg_cos(0, 0.25), 0.5);
    EXPECT_GT(sample_hg_cos(0.9, 0.5), 0.5);  // forward scattering for g > 0  // g = 0: uniform in cos theta
}

TEST(Medium, SampledDirectionsFollowHgAroundTheDirectionOfTravel) {
    // Chi-square of the cosine to the incoming direction in 40 equiprobable bins, and the
    // azimuth's uniformity, for an arbitrary incoming direction.
    const glm::dvec3 d_in = glm::normalize(glm::dvec3(0.3, -0.8, 0.5));
    for (double g : {-0.6, 0.3, 0.8}) {
        Medium m;
        m.g = g;
        Rng rng(5, uint64_t(g * 100 + 100));
        const int bins = 40, n = 200000;
        std::vector<int> count(bins, 0);
        const Frame f(d_in);
        double cos_az = 0;
        for (int i = 0; i < n; ++i) {
            glm::dvec3 d = m.sample_phase(d_in, rng);
            ASSERT_NEAR(glm::length(d), 1, 1e-12);
            double u = hg_cdf(g, glm::dot(d, d_in));
            count[std::min(bins - 1, int(u * bins))]++;
            cos_az +=
                glm::dot(d, f.t) / std::max(1e-300, std::sqrt(1 - glm::dot(d, d_in) * glm::dot(d, d_in)));
            EXPECT_NEAR(m.phase(d_in, d), hg_phase(g, glm::dot(d, d_in)), 0);
        }
        double chi2 = 0, e = double(n) / bins;
        for (int c : count) chi2 += (c - e) * (c - e) / e;
        // 39 degrees of freedom: P(chi2 > 80) ~ 1e-4.
        EXPECT_LT(chi2, 80) << "g " << g;
        // E[cos(azimuth)] = 0, standard error 1/sqrt(2n).
        EXPECT_NEAR(cos_az / n, 0, 5 / std::sqrt(2.0 * n)) << "g " << g;
    }
}

TEST(Medium, IsotropicMediumDrawsWhatItDrewBefore) {
    // g = 0 must not change a single random number: photons and paths stay bit-identical.
    Medium m;
    Rng a(9, 3), b(9, 3);
    for (int i = 0; i < 100; ++i) {
        glm::dvec3 d = m.sample_phase(glm::dvec3(0, 0, 1), a), e = sample_sphere(b);
        ASSERT_EQ(d, e);
    }
    EXPECT_EQ(m.phase(glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0)), kIsotropicPhase);
}

}  // namespace
}  // namespace vp
