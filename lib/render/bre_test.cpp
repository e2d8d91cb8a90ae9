#include "render/bre.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "render/lod.h"
#include "util/test_draws.h"

using namespace vp;

TEST(Bre, BiweightKernelIntegratesToOneOverTheDisc) {
    // Polar midpoint rule: ∫_0^1 K2(r^2) 2 pi r dr.
    double sum = 0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
        double r = (i + 0.5) / n;
        sum += biweight_2d(r * r) * 2 * M_PI * r / n;
    }
    EXPECT_NEAR(sum, 1.0, 1e-7);
    EXPECT_EQ(biweight_2d(1.0), 0.0);
}

TEST(Bre, UniformSlabMatchesAnalyticInScatter) {
    // Photons uniform in the slab |x|,|y| < 2, 0 < z < 1: rho = N Phi / (paths V).
    std::mt19937_64 rng(21);
    std::uniform_real_distribution<float> u(0, 1);
    PhotonSet set;
    const size_t n = 200000;
    set.paths = 1000;
    set.photons.resize(n);
    for (auto &p : set.photons) {
        p.pos = {4 * u(rng) - 2, 4 * u(rng) - 2, u(rng)};
        p.power = {2.0f, 1.0f, 0.5f};
        p.dir = {0, 0, 1};
    }
    // A few surface photons that must be ignored.
    for (int i = 0; i < 1000; ++i) {
        Photon p;
        p.pos = {0, 0, 0.5f};
        p.power = {1e6f, 1e6f, 1e6f};
        p.flags = kPhotonSurface;
        set.photons.push_back(p);
    }
    BreOptions opt;
    BeamRadianceEstimate bre(set, opt);
    EXPECT_EQ(bre.photon_count(), n);
    const double volume = 16.0;
    const glm::dvec3 rho = glm::dvec3(2.0, 1.0, 0.5) * (double(n) / 1000.0 / volume);
    const glm::dvec3 sigma(0.0, 0.7, 2.0);
    // Rays straight down through the slab from above, origins spread over the middle.
    glm::dvec3 mean(0.0);
    int rays = 0;
    for (int i = 0; i < 400; ++i) {
        MediumSegment s;
        s.o = glm::dvec3(-0.8 + 1.6 * (i % 20) / 19.0, -0.8 + 1.6 * (i / 20) / 19.0, 1.5);
        s.d = glm::dvec3(0, 0, -1);
        s.length = 3.0;
        s.sigma_t = sigma;
        EstimatorStats st;
        mean += bre.radiance(s, st);
        ++rays;
    }
    mean /= double(rays);
    for (int c = 0; c < 3; ++c) {
        // From z = 1.5 down: the slab spans t in [0.5, 1.5].
        double tr = sigma[c] > 0 ? (std::exp(-0.5 * sigma[c]) - std::exp(-1.5 * sigma[c])) / sigma[c] : 1.0;
        double want = rho[c] / (4 * M_PI) * tr;
        EXPECT_NEAR(mean[c] / want, 1.0, 0.02) << "channel " << c;
    }
    // A segment that starts inside the slab and stops inside it: t in [0, 0.4].
    MediumSegment s;
    s.o = glm::dvec3(0.1, 0.2, 0.7);
    s.d = glm::dvec3(0, 0, -1);
    s.length = 0.4;
    s.sigma_t = glm::dvec3(0.0);
    glm::dvec3 acc(0.0);
    for (int i = 0; i < 100; ++i) {
        s.o.x = -0.5 + i * 0.01;
        EstimatorStats st;
        acc += bre.radiance(s, st);
    }
    EXPECT_NEAR(acc.x / 100 / (rho.x / (4 * M_PI) * 0.4), 1.0, 0.03);
}

TEST(Bre, AgreesWithTheGaussianItsPhotonsWereDrawnFrom) {
    // Photons sampled from a known smooth two-component mixture: BRE of the photons and
    // brute force over the mixture estimate the same radiance.
    std::vector<Gaussian> mix(2);
    mix[0].mean = glm::dvec3(-0.3, 0, 0);
    mix[0].cov = Sym3{0.09, 0.02, 0, 0.04, 0, 0.06};
    mix[0].power = glm::dvec3(1.0, 0.8, 0.6);
    mix[1].mean = glm::dvec3(0.4, 0.1, 0.1);
    mix[1].cov = Sym3{0.03, 0, 0, 0.08, 0.01, 0.05};
    mix[1].power = glm::dvec3(0.5, 0.7, 0.9);
    std::mt19937_64 rng(22);
    std::normal_distribution<double> nd(0, 1);
    PhotonSet set;
    const size_t n = 400000;
    set.paths = n;
    for (int c = 0; c < 2; ++c) {
        Cholesky ch(mix[size_t(c)].cov);
        for (size_t i = 0; i < n / 2; ++i) {
            glm::dvec3 z = draw_vec3([&] { return nd(rng); });
            glm::dvec3 x = mix[size_t(c)].mean + glm::dvec3(ch.l00 * z.x, ch.l10 * z.x + ch.l11 * z.y,
                                                            ch.l20 * z.x + ch.l21 * z.y + ch.l22 * z.z);
            Photon p;
            p.pos = glm::vec3(x);
            p.power = glm::vec3(mix[size_t(c)].power * 2.0);  // n/2 photons carry the component's power
            set.photons.push_back(p);
        }
    }
    BeamRadianceEstimate bre(set, BreOptions());
    BruteForceGmm gmm(mix);
    double se = 0, ref = 0;
    for (int i = 0; i < 200; ++i) {
        MediumSegment s;
        s.o = glm::dvec3(-0.6 + 1.2 * (i % 20) / 19.0, -0.4 + 0.8 * (i / 20) / 9.0, 3);
        s.d = glm::dvec3(0, 0, -1);
        s.length = 6;
        s.sigma_t = glm::dvec3(0.2);
        EstimatorStats st;
        glm::dvec3 a = bre.radiance(s, st), b = gmm.radiance(s, st);
        se += std::pow(a.y - b.y, 2);
        ref += b.y * b.y;
    }
    // BRE's kernel blur and noise: a few percent RMS on this smooth density.
    EXPECT_LT(std::sqrt(se / ref), 0.05);
}
