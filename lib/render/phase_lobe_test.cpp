#include "render/phase_lobe.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "util/sampling.h"
#include "util/vmf.h"
#include "scene/medium.h"
#include "render/test_phase_lobe_series.h"

using namespace vp;

namespace {
// ∫ hg(g, w . v) p(mu . w) dw by quadrature over the sphere for a lobe p about mu, given by
// its inverse CDF in the polar cosine t: t(u) at midpoints u (so the lobe's weight is uniform
// in u), the azimuth of hg about mu in closed form (Gradshteyn 2.575: ∫_0^pi (a - b cos
// phi)^{-3/2} dphi = 2 E(k) / ((a - b) sqrt(a + b)), k^2 = 2b / (a + b)).
template <class InverseCdf>
double lobe_quadrature(double g, double c, int n, InverseCdf &&t_of_u) {
    const double sc = std::sqrt(std::max(0.0, 1 - c * c));
    double sum = 0;
    for (int i = 0; i < n; ++i) {
        // u = s^2 (3 - 2s) flattens the square-root ends of sin(t) so the midpoint rule converges.
        const double sm = (i + 0.5) / n, u = sm * sm * (3 - 2 * sm), du = 6 * sm * (1 - sm);
        const double t = t_of_u(u), st = std::sqrt(std::max(0.0, 1 - t * t));
        const double a = 1 + g * g - 2 * g * t * c, b = std::fabs(2 * g * st * sc);
        const double k = a + b > 0 ? std::sqrt(2 * b / (a + b)) : 0.0;
        const double mean_phi =
            2 * std::comp_ellint_2(std::min(k, 1.0)) / ((a - b) * std::sqrt(a + b)) / M_PI;
        sum += kIsotropicPhase * (1 - g * g) * mean_phi * du;
    }
    return sum / n;
}

// F(g, kappa, c), the vMF lobe's, independent of the series.
double quadrature(double g, double kappa, double c, int n = 20000) {
    return lobe_quadrature(g, c, n, [kappa](double u) {
        return kappa > 0 ? 1 + std::log1p((1 - u) * std::expm1(-2 * kappa)) / kappa : 2 * u - 1;
    });
}

// The same by a plain 2D midpoint rule over (t, phi), to check the closed-form azimuth.
double brute_quadrature(double g, double kappa, double c, int n) {
    const double sc = std::sqrt(1 - c * c);
    double sum = 0;
    for (int i = 0; i < n; ++i) {
        const double u = (i + 0.5) / n;
        const double t = 1 + std::log1p((1 - u) * std::expm1(-2 * kappa)) / kappa;
        const double st = std::sqrt(std::max(0.0, 1 - t * t));
        for (int j = 0; j < n; ++j) {
            const double phi = M_PI * (j + 0.5) / n;
            sum += hg_phase(g, t * c + st * sc * std::cos(phi));
        }
    }
    return sum / (double(n) * n);
}
}  // namespace

TEST(PhaseLobe, QuadratureAzimuthMatchesTwoDimensionalSum) {
    EXPECT_NEAR(quadrature(0.7, 3, 0.3), brute_quadrature(0.7, 3, 0.3, 2000), 1e-4 * quadrature(0.7, 3, 0.3));
}

TEST(PhaseLobe, SeriesMatchesQuadratureOverTheSphere) {
    for (double g : {0.0, 0.5, 0.9, -0.5})
        // 1000 for g = 0.9 (series to l = 352) is where an upward Bessel-ratio recurrence
        // went wrong (F 3% off behind; at g = 0.8 kappa = 175, 8e4 times); 1e6 (the largest a fit
        // makes) needs the downward one started far enough out.
        for (double kappa : {0.0, 1.0, 10.0, 100.0, 1000.0, 1e6})
            for (double c : {-1.0, -0.6, 0.0, 0.5, 0.9, 0.99, 1.0}) {
                const double q = quadrature(g, kappa, c);
                EXPECT_NEAR(test::phase_lobe_series(g, kappa, c), q, 1e-6 * q)
                    << g << " " << kappa << " " << c;
            }
}

TEST(Vmf, LobeFromSumsRecoversAVmfAndADeltaOnAUniformBase) {
    std::mt19937_64 rng(4);
    std::uniform_real_distribution<double> u(0, 1);
    const glm::dvec3 mu = glm::normalize(glm::dvec3(1, 2, -2));
    for (double kappa : {1.0, 10.0, 100.0}) {
        double W = 0;
        glm::dvec3 D(0.0);
        Sym3 DD;
        for (int i = 0; i < 200000; ++i) {
            const double v = u(rng), phi = 2 * M_PI * u(rng);
            const double t = 1 + std::log1p((1 - v) * std::expm1(-2 * kappa)) / kappa;
            const double st = std::sqrt(std::max(0.0, 1 - t * t));
            const glm::dvec3 d = Frame(mu).to_world({st * std::cos(phi), st * std::sin(phi), t});
            W += 1;
            D += d;
            DD += Sym3::outer(d);
        }
        const Lobe l = lobe_from_sums(W, D, DD);
        EXPECT_NEAR(l.kappa, kappa, 0.03 * kappa) << kappa;
        EXPECT_GT(l.alpha, 0.97) << kappa;
        EXPECT_GT(glm::dot(l.mu, mu), std::cos(0.01)) << kappa;
    }
    // 40 % of the directions exactly along mu, the rest uniform: a delta of weight 0.4.
    double W = 0;
    glm::dvec3 D(0.0);
    Sym3 DD;
    for (int i = 0; i < 200000; ++i) {
        glm::dvec3 d = mu;
        if (!(u(rng) < 0.4)) {
            const double v = u(rng), w = u(rng);  // g++'s order as arguments (util/test_draws.h)
            d = sample_sphere(w, v);
        }
        W += 1;
        D += d;
        DD += Sym3::outer(d);
    }
    const Lobe l = lobe_from_sums(W, D, DD);
    EXPECT_NEAR(l.alpha, 0.4, 0.01);
    EXPECT_GT(l.kappa, 300);
}

// The exact moments of vMF lobes on a uniform base give back their kappa and alpha, each
// inversion in a few Newton steps (a wrong slope falls back to bisection: 40 and more steps).
TEST(Vmf, LobeFromMomentsInvertsExactMomentsInAFewSteps) {
    for (double kappa : {0.5, 2.0, 10.0, 100.0, 1e3, 1e5})
        for (double alpha : {0.2, 0.6, 0.95}) {
            const double m1 = alpha * vmf_mean_resultant(kappa), m2 = alpha * vmf_p2(kappa);
            const Lobe l = lobe_from_moments({0, 0, 1}, m1, m2);
            EXPECT_NEAR(l.kappa, kappa, 1e-9 * kappa) << kappa << " " << alpha;
            EXPECT_NEAR(l.alpha, alpha, 1e-9) << kappa << " " << alpha;
            int steps = 0;
            const double k =
                vmf_kappa_of_p2_ratio(m2 / m1, std::log(vmf_kappa(m1)), std::log(kMaxLobeKappa), &steps);
            EXPECT_EQ(k, l.kappa);
            EXPECT_LE(steps, 7) << kappa << " " << alpha << " " << steps;
        }
}

TEST(Vmf, KappaInvertsTheMeanResultantLength) {
    for (double k : {1e-4, 0.01, 0.5, 1.0, 3.0, 10.0, 100.0, 1e4}) {
        const double r = vmf_mean_resultant(k);
        EXPECT_NEAR(vmf_kappa(r), k, 1e-7 * k) << k;
    }
    EXPECT_EQ(vmf_kappa(0), 0);
    EXPECT_EQ(vmf_kappa(1), kMaxLobeKappa);
    EXPECT_NEAR(vmf_mean_resultant(2.0), 1 / std::tanh(2.0) - 0.5, 1e-15);
}

namespace {
// ∫ hg(g, w . v) hg(h, mu . w) dw by quadrature, independent of the closed form.
double hg_lobe_quadrature(double g, double h, double c, int n = 200000) {
    return lobe_quadrature(g, c, n, [h](double u) { return sample_hg_cos(h, u); });
}
}  // namespace

TEST(HgLobe, PhaseOverAnHgLobeIsHgOfTheProduct) {
    const glm::dvec3 mu = glm::normalize(glm::dvec3(-1, 2, 2));
    for (double g : {0.5, 0.9, -0.5})
        for (double h : {0.3, 0.8, 0.95})
            for (double c : {-1.0, -0.3, 0.5, 0.9, 1.0}) {
                const glm::dvec3 v = Frame(mu).to_world({std::sqrt(1 - c * c), 0.0, c});
                const double q = hg_lobe_quadrature(g, h, c);
                // Weight 0.6 on the HG part: the uniform rest adds 0.4 / (4 pi).
                EXPECT_NEAR(hg_lobe_phase(g, {mu, h, 0.6}, v), 0.6 * q + 0.4 * kIsotropicPhase, 1e-4 * q)
                    << g << " " << h << " " << c;
            }
}

TEST(HgLobe, KeepsTheStoredLobesTwoMoments) {
    // The renderers' reading of a stored lobe of vMF weight alpha < 1 has the same
    // m1 = E[mu . w] and m2 = E[P2(mu . w)]: alpha h and alpha h^2 for an HG lobe.
    for (const Lobe &l : {Lobe{{0, 1, 0}, 10, 0.8}, Lobe{{1, 0, 0}, 100, 0.5}, Lobe{{0, 0, 1}, 1e6, 0.3}}) {
        const PreparedHgLobe p = prepare_hg_lobe(l);
        EXPECT_EQ(p.mu, l.mu);
        EXPECT_NEAR(p.alpha * p.h, lobe_m1(l), 1e-12) << l.kappa;
        EXPECT_NEAR(p.alpha * p.h * p.h, lobe_m2(l), 1e-12) << l.kappa;
        EXPECT_LT(p.alpha, 1.0);
    }
    // A plain vMF has m2 < m1^2, less peaked than any HG lobe of its mean: it reads as the
    // plain HG lobe of the mean. A uniform lobe reads as uniform.
    for (double kappa : {1.0, 30.0, 1e4}) {
        const PreparedHgLobe p = prepare_hg_lobe({{0, 0, 1}, kappa, 1});
        EXPECT_LT(lobe_m2({{0, 0, 1}, kappa, 1}), std::pow(vmf_mean_resultant(kappa), 2)) << kappa;
        EXPECT_EQ(p.h, vmf_mean_resultant(kappa)) << kappa;
        EXPECT_EQ(p.alpha, 1.0) << kappa;
    }
    EXPECT_EQ(prepare_hg_lobe(Lobe()).alpha, 0.0);
}
