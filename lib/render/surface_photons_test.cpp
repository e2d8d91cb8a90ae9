#include "render/surface_photons.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "render/bre.h"

using namespace vp;

namespace {

// The estimate as documented in surface_photons.h, by brute force: the k nearest photons by
// (float squared distance, index), radius the k-th distance (or the limit), biweight kernel,
// only photons arriving on the side of n.
double brute_force(const std::vector<Photon> &ph, double scale, const glm::dvec3 &p, const glm::dvec3 &n,
                   uint32_t k, double max_radius) {
    const float max2 =
        max_radius > 0 ? float(max_radius * max_radius) : std::numeric_limits<float>::infinity();
    std::vector<PointKdTree::Neighbour> all;
    for (uint32_t i = 0; i < ph.size(); ++i) {
        const glm::vec3 d = ph[i].pos - glm::vec3(p);
        const float d2 = glm::dot(d, d);
        if (d2 < max2) all.push_back({d2, i});
    }
    std::sort(all.begin(), all.end());
    if (all.size() > k) all.resize(k);
    if (all.empty()) return 0;
    const double r2 = all.size() == k ? double(all.back().dist2) : double(max2);
    if (!(r2 > 0) || std::isinf(r2)) return 0;
    double e = 0;
    for (const auto &x : all)
        if (glm::dot(glm::dvec3(ph[x.index].dir), n) < 0)
            e += double(float(ph[x.index].power.x * float(scale))) * biweight_2d(double(x.dist2) / r2);
    return e / r2;
}

}  // namespace

// The radius guess carried from one lookup to the next (surface_photons.h) must not change
// the estimate: a walk across a dense blob, a sparse field and an empty gap, where the guess
// is too small, too large and about right in turn, matches the plain k-NN estimate.
TEST(SurfacePhotons, RadiusGuessKeepsTheKnnEstimate) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<float> u(0, 1);
    std::normal_distribution<float> g(0, 1);
    PhotonSet set;
    set.paths = 1000;
    for (int i = 0; i < 40000; ++i) {
        Photon p;
        if (i % 4 == 0)
            p.pos = {0.02f * g(rng), 0, 0.02f * g(rng)};  // a caustic-like blob at the origin
        else
            p.pos = {4 * u(rng) - 2, 0, 2 * u(rng) - 1};  // a sparse field over [-2, 2] x [-1, 1]
        if (i % 97 == 0) p.pos = {0.5f, 0, 0.25f};        // coincident photons: ties
        p.power = glm::vec3(0.5f + u(rng), 0, 0);
        p.dir = glm::vec3(0, i % 5 ? -1 : 1, 0);  // most arrive from above
        p.flags = kPhotonSurface;
        set.photons.push_back(p);
    }
    for (double max_radius : {0.0, 0.3}) {
        SurfacePhotonOptions so;
        so.k = 1;
        so.global_k = 120;
        so.max_radius = max_radius;
        SurfacePhotonMap map(set, so);
        ASSERT_EQ(map.global_size(), set.photons.size());
        for (int i = 0; i <= 400; ++i) {
            // Out along x to 6 (beyond the photons), back, and a few jumps into the blob.
            const double t = i < 200 ? 0.03 * i : 0.03 * (400 - i);
            glm::dvec3 q(i % 37 == 0 ? 0.0 : t, 0.001 * (i % 3), i % 53 == 0 ? 0.0 : 0.2);
            if (i % 41 == 0) q = {0.5, 0, 0.25};
            const double want = brute_force(set.photons, set.flux_scale(), q, {0, 1, 0}, 120, max_radius);
            const double got = map.irradiance(q, {0, 1, 0}).x;
            EXPECT_NEAR(got, want, 1e-9 * want) << "lookup " << i << " max radius " << max_radius;
        }
    }
}
