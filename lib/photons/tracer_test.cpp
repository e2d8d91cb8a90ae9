// Photon tracing against analytic solutions. Tolerances are stated as multiples of the
// Monte Carlo standard error measured from the same samples (5 sigma: a false alarm about
// once in 1.7 million runs), so the tests fail on a bias, not on noise.
#include "photons/tracer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <numeric>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "scene/accel.h"
#include "photons/shoot.h"
#include "scene/scene.h"

namespace vp {
namespace {

struct Shot {
    std::vector<Photon> medium, surface;
    uint64_t paths = 0;
    size_t batches = 0;
};

Shot shoot(const Scene &scene, ShootStop stop, uint64_t count, uint64_t seed = 7, bool surface = false,
           size_t batch_photons = kDefaultBatchPhotons) {
    Accel accel(scene);
    TraceOptions to;
    to.seed = seed;
    to.surface_photons = surface;
    PhotonTracer tracer(scene, accel, to);
    ShootOptions so;
    so.stop = stop;
    so.count = count;
    so.progress = false;
    so.batch_photons = batch_photons;
    Shot r;
    shoot_photons(tracer, so, [&](const std::vector<Photon> &m, const std::vector<Photon> &s, uint64_t n) {
        r.medium.insert(r.medium.end(), m.begin(), m.end());
        r.surface.insert(r.surface.end(), s.begin(), s.end());
        r.paths += n;
        ++r.batches;
    });
    return r;
}

Scene scene_from(const std::string &json) { return parse_scene(json, "test.json", ""); }

// Mean and standard error of per-path sums of one channel (paths without photons count 0).
struct PerPath {
    double mean, se;
};
PerPath per_path_power(const std::vector<Photon> &ph, uint64_t paths, int channel,
                       const std::function<bool(const Photon &)> &keep) {
    // Photons of one path are consecutive, but the path boundaries are not recorded; the
    // variance of the per-path sum is bounded using the per-photon second moment, which is
    // exact when each path contributes at most one photon (true where this is used) and
    // conservative otherwise only through the neglected cross terms.
    double s = 0, s2 = 0;
    for (const Photon &p : ph)
        if (keep(p)) {
            s += p.power[channel];
            s2 += double(p.power[channel]) * p.power[channel];
        }
    double mean = s / double(paths), var = s2 / double(paths) - mean * mean;
    return {mean, std::sqrt(std::max(var, 0.0) / double(paths))};
}

// A collimated beam along +x through the slab 0 < x < L of a homogeneous medium, vacuum
// elsewhere. First-scattering events (depth 0) lie along the beam with density
// sigma_s exp(-sigma_t x) per unit power.
std::string slab_scene(const std::string &sigma_s, const std::string &sigma_a,
                       const std::string &more_shapes = "") {
    return R"({"media": {"slab": {"sigma_s": )" + sigma_s + R"(, "sigma_a": )" + sigma_a + R"(}},
      "shapes": [{"type": "box", "min": [0, -5, -5], "max": [2, 5, 5], "interior": "slab",
                  "exterior": "vacuum", "material": {"type": "interface"}})" +
           more_shapes + R"(],
      "lights": [{"type": "directional", "center": [-1, 0, 0], "direction": [1, 0, 0],
                  "radius": 0.01, "power": [1, 2, 3]}]})";
}

TEST(PhotonTracer, BeamInSlabFollowsExponentialDensity) {
    const double L = 2, st = 1.2, ss = 0.9;  // sigma_t, sigma_s (sigma_a = 0.3)
    Scene scene = scene_from(slab_scene("0.9", "0.3"));
    const uint64_t paths = 200000;
    Shot r = shoot(scene, ShootStop::Paths, paths);
    ASSERT_EQ(r.paths, paths);
    std::vector<double> x;
    for (const Photon &p : r.medium)
        if (p.depth == 0) {
            x.push_back(p.pos.x);
            EXPECT_NEAR(p.pos.y, 0, 0.0101);
            EXPECT_FLOAT_EQ(p.dir.x, 1.0f);
        }
    // Kolmogorov-Smirnov against the exponential truncated to [0, L].
    std::sort(x.begin(), x.end());
    double n = double(x.size()), d = 0, norm = 1 - std::exp(-st * L);
    for (size_t i = 0; i < x.size(); ++i) {
        double cdf = (1 - std::exp(-st * x[i])) / norm;
        d = std::max({d, std::fabs(cdf - i / n), std::fabs(cdf - (i + 1) / n)});
    }
    // Critical value at alpha = 0.001: 1.95 / sqrt(n).
    EXPECT_LT(d, 1.95 / std::sqrt(n)) << "KS distance over " << n << " photons";
    // Single-scattering count: a path scatters first inside the slab with probability
    // (1 - exp(-sigma_t L)) * albedo.
    double p = norm * ss / st;
    double se = std::sqrt(p * (1 - p) / double(paths));
    EXPECT_NEAR(n / double(paths), p, 5 * se);
}

TEST(PhotonTracer, ChromaticSlabMatchesSingleScatteringPower) {
    // Channels with different sigma_t exercise the spectral-MIS free-flight weights.
    const double L = 2;
    const Rgb ss(0.2, 0.9, 2.0), sa(0.1, 0.3, 0.5), power(1, 2, 3);
    // A second slab 3 < x < 4 behind a vacuum gap sees the beam transmitted by the first.
    Scene scene =
        scene_from(slab_scene("[0.2, 0.9, 2.0]", "[0.1, 0.3, 0.5]",
                              R"(, {"type": "box", "min": [3, -5, -5], "max": [4, 5, 5], "interior": "slab",
              "exterior": "vacuum", "material": {"type": "interface"}})"));
    ASSERT_EQ(scene.shapes.size(), 2u);
    const uint64_t paths = 200000;
    Shot r = shoot(scene, ShootStop::Paths, paths);
    auto first = [](const Photon &p) { return p.depth == 0 && p.pos.x < 2.5; };
    auto second = [](const Photon &p) { return p.depth == 0 && p.pos.x > 2.5; };
    for (int c = 0; c < 3; ++c) {
        double st = ss[c] + sa[c];
        double expect = power[c] * ss[c] / st * (1 - std::exp(-st * L));
        PerPath m = per_path_power(r.medium, paths, c, first);
        EXPECT_NEAR(m.mean, expect, 5 * m.se) << "channel " << c;
        double expect2 = power[c] * ss[c] / st * std::exp(-st * L) * (1 - std::exp(-st * 1.0));
        PerPath m2 = per_path_power(r.medium, paths, c, second);
        EXPECT_NEAR(m2.mean, expect2, 5 * m2.se) << "channel " << c << " behind the first slab";
    }
    // Power density along the beam, channel by channel: chi-square over 10 bins of the
    // expected sigma_s * integral of exp(-sigma_t x), with per-bin variances from the samples.
    const int bins = 10;
    for (int c = 0; c < 3; ++c) {
        double st = ss[c] + sa[c];
        std::vector<double> s(bins, 0), s2(bins, 0);
        for (const Photon &p : r.medium)
            if (p.depth == 0 && p.pos.x < L) {
                int b = std::min(bins - 1, int(p.pos.x / L * bins));
                s[size_t(b)] += p.power[c];
                s2[size_t(b)] += double(p.power[c]) * p.power[c];
            }
        double chi2 = 0;
        for (int b = 0; b < bins; ++b) {
            double x0 = L * b / bins, x1 = L * (b + 1) / bins;
            double expect = power[c] * ss[c] / st * (std::exp(-st * x0) - std::exp(-st * x1));
            double mean = s[size_t(b)] / paths, var = (s2[size_t(b)] / paths - mean * mean) / paths;
            chi2 += (mean - expect) * (mean - expect) / var;
        }
        EXPECT_LT(chi2, 29.6) << "channel " << c;  // chi-square(10) at p = 0.001
    }
}

TEST(PhotonTracer, PointLightInInfiniteMediumConservesEnergy) {
    // Every path is absorbed eventually: total scattered power per path is
    // P * a / (1 - a) per channel, and the first collision lies at mean square distance
    // 2 / sigma_t^2.
    const Rgb ss(0.5, 0.8, 0.9), sa(0.5, 0.2, 0.1), power(4, 5, 6);
    Scene scene = scene_from(R"({"media": {"m": {"sigma_s": [0.5, 0.8, 0.9], "sigma_a": [0.5, 0.2, 0.1]}},
        "default_medium": "m", "lights": [{"type": "point", "position": [0, 0, 0], "power": [4, 5, 6]}]})");
    const uint64_t paths = 40000;
    Shot r = shoot(scene, ShootStop::Paths, paths);
    for (int c = 0; c < 3; ++c) {
        double a = ss[c] / (ss[c] + sa[c]);
        double expect = power[c] * a / (1 - a), sum = 0;
        for (const Photon &p : r.medium) sum += p.power[c];
        // Paths contribute many photons here: estimate the standard error from batches of
        // consecutive photons grouped by the depth-0 photon that starts each path.
        std::vector<double> per_path;
        for (const Photon &p : r.medium) {
            if (p.depth == 0) per_path.push_back(0);
            if (!per_path.empty()) per_path.back() += p.power[c];
        }
        per_path.resize(paths, 0.0);  // paths absorbed before any scattering
        double mean = sum / paths, var = 0;
        for (double v : per_path) var += (v - mean) * (v - mean);
        double se = std::sqrt(var / (paths - 1) / paths);
        EXPECT_NEAR(mean, expect, 5 * se) << "channel " << c;
    }
    // Grey check of the free-flight distance (first events only).
    Scene grey = scene_from(R"({"media": {"m": {"sigma_s": 1.5, "sigma_a": 0.5}}, "default_medium": "m",
        "lights": [{"type": "point", "position": [1, 2, 3], "power": 1}]})");
    Shot g = shoot(grey, ShootStop::Paths, 40000);
    double r2 = 0, r4 = 0, n = 0;
    for (const Photon &p : g.medium)
        if (p.depth == 0) {
            double d2 =
                glm::dot(glm::dvec3(p.pos) - glm::dvec3(1, 2, 3), glm::dvec3(p.pos) - glm::dvec3(1, 2, 3));
            r2 += d2;
            r4 += d2 * d2;
            ++n;
        }
    r2 /= n;
    double se = std::sqrt((r4 / n - r2 * r2) / n);
    EXPECT_NEAR(r2, 2.0 / (2.0 * 2.0), 5 * se);
    // Grey media with roulette q = albedo: every stored photon carries the light's power.
    for (const Photon &p : g.medium) ASSERT_FLOAT_EQ(p.power.x, 1.0f);
}

TEST(PhotonTracer, HgMediumSamplesThePhaseFunctionAndConservesEnergy) {
    // In an infinite grey medium nothing depends on direction (no escape, roulette by albedo),
    // so the cosine between the arrival directions of consecutive photons of a path is exactly
    // the sampled scattering cosine: chi-square against HG(g) in 30 equiprobable bins.
    const double g = 0.7;
    Scene scene =
        scene_from(R"({"media": {"m": {"sigma_s": 0.8, "sigma_a": 0.2, "phase": {"type": "hg", "g": 0.7}}},
        "default_medium": "m", "lights": [{"type": "point", "position": [0, 0, 0], "power": 3}]})");
    const uint64_t paths = 40000;
    Shot r = shoot(scene, ShootStop::Paths, paths);
    const int bins = 30;
    std::vector<double> count(bins, 0.0);
    double pairs = 0, mean_cos = 0;
    for (size_t i = 1; i < r.medium.size(); ++i) {
        const Photon &a = r.medium[i - 1], &b = r.medium[i];
        if (b.depth != a.depth + 1) continue;  // b starts another path
        double mu = std::clamp(double(glm::dot(a.dir, b.dir)), -1.0, 1.0);
        double u = (1 - g * g) / (2 * g) * (1 / std::sqrt(1 + g * g - 2 * g * mu) - 1 / (1 + g));
        count[std::min(bins - 1, std::max(0, int(u * bins)))] += 1;
        mean_cos += mu;
        ++pairs;
    }
    ASSERT_GT(pairs, 100000);
    double chi2 = 0, e = pairs / bins;
    for (double c : count) chi2 += (c - e) * (c - e) / e;
    EXPECT_LT(chi2, 67) << "29 degrees of freedom: P(chi2 > 67) ~ 1e-4";
    EXPECT_NEAR(mean_cos / pairs, g, 0.01);
    // Energy: the scattered power per path is P a / (1 - a) = 3 * 4 whatever the phase; grey
    // roulette keeps every photon at the light's power, so the photon count carries it.
    double per_path = double(r.medium.size()) * 3 / double(paths);
    // Photons per path are geometric with mean a / (1 - a) = 4, variance a / (1 - a)^2 = 20.
    EXPECT_NEAR(per_path, 12, 5 * 3 * std::sqrt(20.0 / double(paths)));
    for (const Photon &p : r.medium) ASSERT_FLOAT_EQ(p.power.x, 3.0f);
}

TEST(PhotonTracer, GlassSphereFocusesAtBallLensFocalDistance) {
    // A narrow parallel beam along -y through a glass ball (n = 1.5, R = 1) in thin fog.
    // After two refractions the rays cross the axis at f = n R / (2 (n - 1)) = 1.5 below the
    // centre (paraxial; a beam of radius 0.03 R adds < 0.1 % spherical aberration).
    const double n_glass = 1.5, R = 1, f = n_glass * R / (2 * (n_glass - 1));
    Scene scene = scene_from(R"({"media": {"fog": {"sigma_s": 0.05, "sigma_a": 0.01}},
        "default_medium": {"medium": "fog", "region": {"min": [-2, -4, -2], "max": [2, 4, 2]}},
        "materials": {"glass": {"type": "dielectric", "ior": 1.5}},
        "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "glass"}],
        "lights": [{"type": "directional", "center": [0, 3, 0], "direction": [0, -1, 0], "radius": 0.03,
                    "power": 1}]})");
    Shot r = shoot(scene, ShootStop::Paths, 100000);
    std::vector<double> cross;
    for (const Photon &p : r.medium) {
        // Twice refracted, heading down, scattered below the ball.
        if (p.depth != 2 || !(p.flags & kPhotonCaustic) || p.dir.y > -0.9 || p.pos.y > -1) continue;
        double dx = p.dir.x, dz = p.dir.z, den = dx * dx + dz * dz;
        if (den < 1e-12) continue;
        double s = -(p.pos.x * dx + p.pos.z * dz) / den;  // closest approach to the y axis
        cross.push_back(p.pos.y + s * p.dir.y);
    }
    ASSERT_GT(cross.size(), 1000u);
    std::nth_element(cross.begin(), cross.begin() + cross.size() / 2, cross.end());
    double median = cross[cross.size() / 2];
    EXPECT_NEAR(-median, f, 0.005 * f);
}

TEST(PhotonTracer, OutputDoesNotDependOnThreadsAndCutsExactly) {
    Scene scene = scene_from(R"({"media": {"fog": {"sigma_s": 0.4, "sigma_a": 0.1}},
        "default_medium": {"medium": "fog", "region": {"min": [-2, -0.1, -2], "max": [2, 3, 2]}},
        "materials": {"glass": {"type": "dielectric", "ior": 1.5}, "floor": {"type": "diffuse", "albedo": 0.7}},
        "shapes": [{"type": "sphere", "center": [0, 1, 0], "radius": 0.4, "material": "glass"},
                   {"type": "rectangle", "edge_u": [4, 0, 0], "edge_v": [0, 0, -4], "material": "floor"}],
        "lights": [{"type": "spot", "position": [0, 2.8, 0], "direction": [0, -1, 0], "cone_angle": 25,
                    "power": 50}]})");
    Shot one, two;
    {
        tbb::global_control g(tbb::global_control::max_allowed_parallelism, 1);
        one = shoot(scene, ShootStop::Photons, 30011, 3, true, 4096);
    }
    {
        tbb::global_control g(tbb::global_control::max_allowed_parallelism, 2);
        two = shoot(scene, ShootStop::Photons, 30011, 3, true, 4096);
    }
    ASSERT_EQ(one.medium.size(), 30011u);
    ASSERT_EQ(two.medium.size(), 30011u);
    EXPECT_EQ(one.paths, two.paths);
    EXPECT_EQ(one.batches, two.batches);
    EXPECT_GT(one.batches, 1u);
    EXPECT_EQ(0, std::memcmp(one.medium.data(), two.medium.data(), one.medium.size() * sizeof(Photon)));
    ASSERT_EQ(one.surface.size(), two.surface.size());
    EXPECT_GT(one.surface.size(), 0u);
    // A longer run starts with the same photons; its first `paths` paths are the same paths.
    Shot longer = shoot(scene, ShootStop::Photons, 50000, 3, true);
    EXPECT_EQ(0, std::memcmp(one.medium.data(), longer.medium.data(), one.medium.size() * sizeof(Photon)));
    Shot by_paths = shoot(scene, ShootStop::Paths, one.paths, 3, true);
    ASSERT_GE(by_paths.medium.size(), one.medium.size());
    EXPECT_EQ(0, std::memcmp(one.medium.data(), by_paths.medium.data(), one.medium.size() * sizeof(Photon)));
    // The cut lands inside the last path: the paths run has at most that path's remainder.
    EXPECT_LT(by_paths.medium.size() - one.medium.size(), 200u);
    // Surface photons are caustic photons (after the ball) or global photons (after the fog),
    // never the direct light, on the floor.
    size_t caustic = 0;
    for (const Photon &p : one.surface) {
        ASSERT_EQ(p.flags & ~(kPhotonCaustic | kPhotonPureCaustic), kPhotonSurface);
        if (p.flags & kPhotonPureCaustic) {
            ASSERT_TRUE(p.flags & kPhotonCaustic);
        }
        ASSERT_GT(p.depth, 0);
        ASSERT_NEAR(p.pos.y, 0.0, 1e-5);
        caustic += (p.flags & kPhotonCaustic) != 0;
    }
    EXPECT_GT(caustic, 0u);
    EXPECT_LT(caustic, one.surface.size());
    // A different seed gives different photons.
    Shot other = shoot(scene, ShootStop::Photons, 100, 4);
    EXPECT_NE(0, std::memcmp(one.medium.data(), other.medium.data(), 100 * sizeof(Photon)));
}

TEST(PhotonTracer, LightsEmitInProportionToPower) {
    // Two point lights far apart in an infinite medium of albedo 1/2: a path's first
    // scattering (depth 0) lies near its light, and happens with the same probability for
    // both, so the first events split in the selection ratio 1:3 of the lights' mean powers.
    Scene scene = scene_from(R"({"media": {"m": {"sigma_s": 5, "sigma_a": 5}}, "default_medium": "m",
        "lights": [{"type": "point", "position": [-5, 0, 0], "power": 1},
                   {"type": "point", "position": [5, 0, 0], "power": [2, 3, 4]}]})");
    const uint64_t paths = 400000;
    Shot r = shoot(scene, ShootStop::Paths, paths);
    double left = 0, right = 0;
    for (const Photon &p : r.medium)
        if (p.depth == 0) (p.pos.x < 0 ? left : right) += 1;
    double n = left + right, p = 0.25, se = std::sqrt(p * (1 - p) / n);
    EXPECT_NEAR(left / n, p, 5 * se);
    // Photon powers: light power / selection probability, times the roulette-kept albedo.
    for (const Photon &ph : r.medium) {
        if (ph.pos.x < 0)
            ASSERT_NEAR(ph.power.x, 1 / 0.25, 1e-4);
        else
            ASSERT_NEAR(ph.power.y, 3 / 0.75, 1e-4);
    }
}

// Fresnel away from normal incidence, where the two directions of the interface differ: a
// beam at 60 degrees onto deep glass (n = 1.5) is reflected with probability F(60°) = 0.0892
// (written out below from the s and p amplitudes); a black catcher around the mirror
// direction receives the reflected photons as surface photons. (Issue 19, bug 5: eta
// inverted in the tracer's Fresnel term gives total reflection at 60 degrees.)
TEST(PhotonTracer, ObliqueBeamOnGlassReflectsTheFresnelFraction) {
    const double th = M_PI / 3, n = 1.5;
    const double ci = std::cos(th), st = std::sin(th) / n, ct = std::sqrt(1 - st * st);
    const double rs = (ci - n * ct) / (ci + n * ct), rp = (n * ci - ct) / (n * ci + ct);
    const double F = 0.5 * (rs * rs + rp * rp);
    ASSERT_NEAR(F, 0.0892, 1e-4);
    // Beam along (sin, -cos, 0) onto the top face y = 0 at the origin; the glass is deep and
    // wide enough that light inside never finds its way back to the catcher.
    Scene scene = scene_from(R"({"materials": {"glass": {"type": "dielectric", "ior": 1.5},
                                 "black": {"type": "diffuse", "albedo": 0}},
        "shapes": [{"type": "box", "min": [-1000, -1000, -1000], "max": [1000, 0, 1000], "material": "glass"},
                   {"type": "rectangle", "center": [1.7320508, 1, 0], "edge_u": [0, 0, 1],
                    "edge_v": [-0.5, 0.8660254, 0], "material": "black"}],
        "lights": [{"type": "directional", "center": [-1.7320508, 1, 0], "direction": [0.8660254, -0.5, 0],
                    "radius": 0.01, "power": 1}]})");
    const uint64_t paths = 40000;
    Shot r = shoot(scene, ShootStop::Paths, paths, 7, true);
    ASSERT_EQ(r.paths, paths);
    PerPath got = per_path_power(r.surface, paths, 0, [](const Photon &p) {
        return (p.flags & kPhotonSurface) && p.pos.y > 0.5 && p.dir.y > 0;
    });
    EXPECT_NEAR(got.mean, F, 5 * got.se + 1e-12) << "se " << got.se;
    EXPECT_GT(got.mean, 0.05);
}

// Issue 11 (d): energy bookkeeping on a closed box (diffuse walls, albedo < 1, chromatic fog,
// a mirror ball, a point and a sphere light): nothing escapes, every path's accounts balance
// exactly (TraceTally), and power in = absorbed + escaped in expectation: the residual
// (roulette gain + spectral reweighting - roulette kills, per path) sums to zero within 5
// standard errors (~0.25% of the emitted power with these paths; asserted below 0.3%), and
// within 1% of the emitted power.
TEST(PhotonTracer, ClosedBoxPowerInEqualsPowerAbsorbed) {
    Scene scene = scene_from(R"({"media": {"fog": {"sigma_s": [0.5, 0.8, 0.3], "sigma_a": [0.2, 0.1, 0.3]}},
        "default_medium": "fog",
        "materials": {"wall": {"type": "diffuse", "albedo": [0.7, 0.5, 0.6]},
                      "chrome": {"type": "mirror", "tint": [0.9, 0.8, 0.7]}},
        "shapes": [{"type": "box", "min": [-2, -1, -1.5], "max": [2, 1.5, 1.5], "material": "wall"},
                   {"type": "sphere", "center": [0.8, -0.5, 0.3], "radius": 0.4, "material": "chrome"}],
        "lights": [{"type": "point", "position": [-0.5, 0.5, 0], "power": [3, 4, 5]},
                   {"type": "sphere", "center": [1, 1, -0.8], "radius": 0.15, "power": [2, 2, 1]}]})");
    Accel accel(scene);
    TraceOptions to;
    to.surface_photons = true;
    PhotonTracer tracer(scene, accel, to);
    const uint64_t paths = 120000;
    TraceTally all;
    Rgb residual2(0.0);
    std::vector<Photon> out;
    for (uint64_t i = 0; i < paths; ++i) {
        TraceTally t;
        out.clear();
        tracer.trace_path(i, out, nullptr, &t);
        for (int c = 0; c < 3; ++c) {
            ASSERT_NEAR(t.in()[c], t.out()[c], 1e-9 * t.in()[c]) << "path " << i << " channel " << c;
            const double r = t.absorbed()[c] + t.escaped[c] + t.cut[c] - t.emitted[c];
            residual2[c] += r * r;
        }
        all += t;
    }
    EXPECT_EQ(all.paths, paths);
    EXPECT_EQ(max_channel(all.escaped), 0.0);  // closed
    EXPECT_LT(max_channel(all.cut), 1e-9 * max_channel(all.emitted));
    for (int c = 0; c < 3; ++c) {
        EXPECT_GT(all.absorbed_medium[c], 0.1 * all.emitted[c]);
        EXPECT_GT(all.absorbed_surface[c], 0.1 * all.emitted[c]);
        EXPECT_GT(all.roulette_killed[c], 0.1 * all.emitted[c]);  // roulette does the work here
        const double residual = all.absorbed()[c] + all.escaped[c] + all.cut[c] - all.emitted[c];
        const double se = std::sqrt(residual2[c]);
        EXPECT_LT(se, 0.003 * all.emitted[c]) << "channel " << c;
        EXPECT_LT(std::fabs(residual), 5 * se)
            << "channel " << c << ": absorbed " << all.absorbed()[c] << ", emitted " << all.emitted[c];
        EXPECT_LT(std::fabs(residual), 0.01 * all.emitted[c]);
    }
    // The same photons as without a tally.
    std::vector<Photon> plain, tallied;
    TraceTally t;
    for (uint64_t i = 0; i < 200; ++i) {
        tracer.trace_path(i, plain);
        tracer.trace_path(i, tallied, nullptr, &t);
    }
    ASSERT_EQ(plain.size(), tallied.size());
    EXPECT_EQ(std::memcmp(plain.data(), tallied.data(), plain.size() * sizeof(Photon)), 0);
    std::printf("closed box: emitted %.4g W per path, absorbed in media %.1f%%, at surfaces %.1f%%\n",
                all.emitted.x / double(paths), 100 * all.absorbed_medium.x / all.emitted.x,
                100 * all.absorbed_surface.x / all.emitted.x);
}

// TraceOptions::global_fraction keeps a quarter of the global surface photons, each four times
// as strong, chosen by a hash and not the path's random stream: the kept photons are exactly
// the full run's (scaled), the caustic and medium photons are untouched, and the count and the
// total global power match the full run's within their statistical error.
TEST(PhotonTracer, GlobalFractionThinsGlobalSurfacePhotonsOnly) {
    Scene scene = scene_from(R"({"media": {"fog": {"sigma_s": 0.4, "sigma_a": 0.1}},
        "default_medium": "fog",
        "materials": {"wall": {"type": "diffuse", "albedo": 0.7}, "glass": {"type": "dielectric", "ior": 1.5}},
        "shapes": [{"type": "box", "min": [-2, -1, -1.5], "max": [2, 1.5, 1.5], "material": "wall"},
                   {"type": "sphere", "center": [0.3, 0.2, 0], "radius": 0.4, "material": "glass"}],
        "lights": [{"type": "point", "position": [0, 1.2, 0], "power": 5}]})");
    Accel accel(scene);
    TraceOptions all_opt, quarter_opt;
    all_opt.surface_photons = quarter_opt.surface_photons = true;
    quarter_opt.global_fraction = 0.25;
    PhotonTracer all(scene, accel, all_opt), quarter(scene, accel, quarter_opt);
    std::vector<Photon> a, q, kept;
    size_t globals = 0;
    double power_all = 0, power_quarter = 0;
    for (uint64_t i = 0; i < 20000; ++i) {
        a.clear();
        q.clear();
        all.trace_path(i, a);
        quarter.trace_path(i, q);
        // q is a in order, less some global surface photons.
        size_t j = 0;
        for (const Photon &p : a) {
            const bool global = (p.flags & kPhotonSurface) && !(p.flags & kPhotonCaustic);
            globals += global;
            if (global) power_all += p.power.x;
            if (j < q.size() && q[j].pos == p.pos && q[j].depth == p.depth) {
                ASSERT_EQ(q[j].flags, p.flags);
                ASSERT_EQ(q[j].power, global ? p.power * 4.f : p.power) << "path " << i;
                if (global) power_quarter += q[j].power.x, kept.push_back(q[j]);
                ++j;
            } else {
                ASSERT_TRUE(global) << "path " << i << ": a medium or caustic photon was dropped";
            }
        }
        ASSERT_EQ(j, q.size()) << "path " << i;
    }
    ASSERT_GT(globals, 20000u);
    const double n = double(globals), sd = std::sqrt(n * 0.25 * 0.75);
    EXPECT_NEAR(double(kept.size()), 0.25 * n, 4 * sd);
    // Each global photon's power is kept with probability 1/4 and scaled by 4: the variance of
    // the kept sum is 3 times the sum of squares, so 4 standard errors are below 10% here.
    EXPECT_NEAR(power_quarter, power_all, 0.1 * power_all);
}

}  // namespace
// A stream ends where its before_chunk hook throws (photon-shoot's, once the reader has gone):
// no chunk starts after that, and the exception reaches the caller.
TEST(Shoot, StreamStopsAtTheChunkWhoseHookThrows) {
    Scene scene = scene_from(slab_scene("0.9", "0.3"));
    Accel accel(scene);
    TraceOptions to;
    PhotonTracer tracer(scene, accel, to);
    ShootOptions so;
    so.stop = ShootStop::Stream;
    so.progress = false;
    so.batch_photons = 2000;
    int calls = 0;
    so.before_chunk = [&] {
        if (++calls == 40) throw std::runtime_error("reader gone");
    };
    size_t batches = 0;
    // (Should the hook never be asked, the stream would run forever: the sink ends it.)
    EXPECT_THROW(shoot_photons(tracer, so,
                               [&](const std::vector<Photon> &, const std::vector<Photon> &, uint64_t) {
                                   if (++batches > 1000) throw std::logic_error("the hook was never asked");
                               }),
                 std::runtime_error);
    EXPECT_EQ(calls, 40);
    EXPECT_GT(batches, 0u);  // chunks before it were traced and written
}

}  // namespace vp
