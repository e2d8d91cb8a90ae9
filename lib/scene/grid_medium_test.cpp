// Grid media (scene/grid_medium.h, io/vdb_grid.h): the reader's checks and padding, lookup,
// the DDA's optical depth, the piecewise transmittance against analytic products, and delta
// tracking's collision density against the analytic one. Statistical tolerances are stated
// in standard errors (or the KS statistic's quantiles) of the same samples.
#include "scene/grid_medium.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "scene/medium.h"
#include "util/rng.h"
#include "util/sampling.h"
#include "util/error.h"
#include "util/test_draws.h"

namespace vp {
namespace {

// An n^3 grid (nx, ny, nz) at spacing h whose first voxel centre is `origin`.
VoxelGrid make_grid(glm::ivec3 n, double h, glm::dvec3 origin, const std::function<float(int, int, int)> &f) {
    VoxelGrid g;
    g.dims = n;
    g.index_to_world = glm::dmat4(h);
    g.index_to_world[3] = glm::dvec4(origin, 1.0);
    for (int k = 0; k < n.z; ++k)
        for (int j = 0; j < n.y; ++j)
            for (int i = 0; i < n.x; ++i) g.values.push_back(f(i, j, k));
    return g;
}

std::string write_file(const std::string &name, const std::string &bytes) {
    const std::string path = testing::TempDir() + "/" + name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
}

std::string error_of(const std::function<void()> &f) {
    try {
        f();
    } catch (const Error &e) {
        return e.what();
    }
    return "(no error)";
}

// The layout of tests/progs/make-smoke: N voxel centres filling [-1, 1] at spacing 2/N.
VoxelGrid cube(int n, const std::function<float(int, int, int)> &f) {
    const double h = 2.0 / n;
    return make_grid(glm::ivec3(n), h, glm::dvec3(-1 + 0.5 * h), f);
}

TEST(GridMedium, ReaderPadsTheActiveBoxAndKeepsValuesAndTransform) {
    VoxelGrid g = cube(6, [](int i, int j, int k) { return float(1 + i + 10 * j + 100 * k); });
    g.lo = glm::ivec3(3, -2, 5);
    const std::string path = write_file("pad.vdb", vdb_grid_bytes("density", g));
    const VoxelGrid r = read_vdb_grid(path, "density");
    EXPECT_EQ(r.dims, glm::ivec3(8));
    EXPECT_EQ(r.lo, g.lo - 1);
    for (int c = 0; c < 4; ++c)
        for (int e = 0; e < 4; ++e) EXPECT_DOUBLE_EQ(r.index_to_world[c][e], g.index_to_world[c][e]);
    for (int k = 0; k < 8; ++k)
        for (int j = 0; j < 8; ++j)
            for (int i = 0; i < 8; ++i) {
                const bool pad = i == 0 || j == 0 || k == 0 || i == 7 || j == 7 || k == 7;
                EXPECT_EQ(r.at(i, j, k), pad ? 0.f : g.at(i - 1, j - 1, k - 1));
            }
}

TEST(GridMedium, BadGridsGiveClearErrors) {
    const auto ok = cube(4, [](int, int, int) { return 1.f; });
    const std::string good = write_file("good.vdb", vdb_grid_bytes("density", ok));
    EXPECT_EQ(error_of([&] { read_vdb_grid("/nonexistent/x.vdb", "density"); }),
              "/nonexistent/x.vdb: cannot open the grid file");
    EXPECT_EQ(error_of([&] { read_vdb_grid(good, "smoke"); }),
              good + ": has no grid \"smoke\" (grids: \"density\")");
    const std::string dbl = write_file("double.vdb", vdb_grid_bytes("density", ok, true));
    EXPECT_EQ(error_of([&] { read_vdb_grid(dbl, "density"); }),
              dbl + ": grid \"density\" holds double values, not float (a density grid is a float grid)");
    const std::string neg =
        write_file("neg.vdb", vdb_grid_bytes("density", cube(4, [](int i, int j, int k) {
                                                 return i == 2 && j == 1 && k == 3 ? -0.5f : 1.f;
                                             })));
    EXPECT_EQ(
        error_of([&] { read_vdb_grid(neg, "density"); }),
        neg + ": grid \"density\" has value -0.5 at voxel (2, 1, 3): densities must be finite and >= 0");
    const std::string nan = write_file(
        "nan.vdb", vdb_grid_bytes("density", cube(4, [](int i, int, int) { return i == 1 ? NAN : 1.f; })));
    EXPECT_NE(error_of([&] {
                  read_vdb_grid(nan, "density");
              }).find(": grid \"density\" has value nan at voxel (1, "),
              std::string::npos);
    const std::string inf = write_file(
        "inf.vdb",
        vdb_grid_bytes("density", cube(4, [](int i, int, int) { return i == 1 ? INFINITY : 1.f; })));
    EXPECT_NE(error_of([&] { read_vdb_grid(inf, "density"); }).find("has value inf at voxel"),
              std::string::npos);
    const std::string junk = write_file("junk.vdb", "not a grid file at all");
    EXPECT_EQ(
        error_of([&] { read_vdb_grid(junk, "density"); }).rfind(junk + ": not a readable OpenVDB file (", 0),
        0u);
    // A sparse grid whose box is huge: 8 voxels 1100 apart.
    const std::string huge = write_file(
        "huge.vdb", vdb_grid_bytes("density", cube(2, [](int, int, int) { return 1.f; }), false, 1100));
    EXPECT_EQ(
        error_of([&] { read_vdb_grid(huge, "density"); }),
        huge +
            ": grid \"density\" spans 1103 x 1103 x 1103 voxels (its active box padded by one), more than "
            "the 536870912 a grid may have");
}

TEST(GridMedium, ConstantGridIsExactlyConstantInsideAndZeroOutside) {
    const DensityGrid g(
        make_grid(glm::ivec3(5, 4, 3), 0.5, glm::dvec3(1, 2, 3), [](int, int, int) { return 0.7f; }),
        glm::dmat4(1.0), "test");
    for (double x : {1.0, 1.3, 2.49, 3.0})
        for (double z : {3.0, 3.7, 4.0}) EXPECT_EQ(g.density({x, 2.8, z}), double(0.7f));
    EXPECT_EQ(g.density({0.99, 2.5, 3.5}), 0.0);
    EXPECT_EQ(g.density({2, 2.5, 4.01}), 0.0);
    glm::dvec3 lo, hi;
    g.bounds(lo, hi);
    EXPECT_EQ(lo, glm::dvec3(1, 2, 3));
    EXPECT_EQ(hi, glm::dvec3(3, 3.5, 4));
}

TEST(GridMedium, ZeroDensityGridIsAnEmptyMedium) {
    Medium m;
    m.sigma_s = Rgb(1.0);
    m.grid =
        std::make_shared<const DensityGrid>(cube(8, [](int, int, int) { return 0.f; }), glm::dmat4(1.0), "t");
    EXPECT_TRUE(m.empty());
    // Read from a file: no active voxel at all.
    const std::string path =
        write_file("zero.vdb", vdb_grid_bytes("density", cube(8, [](int, int, int) { return 0.f; })));
    const VoxelGrid r = read_vdb_grid(path, "density");
    EXPECT_EQ(r.size(), 0u);
    m.grid = std::make_shared<const DensityGrid>(r, glm::dmat4(1.0), "t");
    EXPECT_TRUE(m.empty());
    EXPECT_EQ(m.transmittance({-2, 0, 0}, {1, 0, 0}, 4.0), Rgb(1.0));
}

// The DDA's per-cell midpoint sum against brute-force fine quadrature of the trilinear
// density, on random rays through a random grid placed by a rotation and scale: a skipped or
// doubled cell changes the sum by a whole cell's share.
TEST(GridMedium, OpticalDepthByDdaMatchesFineQuadrature) {
    Rng rng(11, 0);
    const DensityGrid g(
        make_grid(glm::ivec3(13, 9, 21), 0.1, glm::dvec3(-0.6, -0.4, -1.0),
                  [&](int i, int j, int k) {
                      // Zero on the faces: continuous, so the fine sum converges fast.
                      const bool face = i == 0 || j == 0 || k == 0 || i == 12 || j == 8 || k == 20;
                      return face ? 0.f : float(rng.uniform());
                  }),
        glm::rotate(glm::dmat4(1.0), 0.7, glm::dvec3(1, 2, 3)) * glm::scale(glm::dmat4(1.0), glm::dvec3(1.5)),
        "test");
    for (int r = 0; r < 40; ++r) {
        const glm::dvec3 o = 3.0 * (draw_vec3([&] { return rng.uniform(); }) - 0.5);
        const glm::dvec3 d = sample_sphere(rng);
        const double t0 = 0.5 * rng.uniform(), t1 = t0 + 3 * rng.uniform();
        const double dda = g.optical_depth(o, d, t0, t1);
        const int steps = 200000;
        double fine = 0;
        for (int s = 0; s < steps; ++s) fine += g.density(o + (t0 + (s + 0.5) * (t1 - t0) / steps) * d);
        fine *= (t1 - t0) / steps;
        // Simpson per cell is exact for the cubic the trilinear density is along a line in a
        // cell; the fine midpoint sum is off by ~1e-9. A skipped or doubled cell: ~1e-2.
        EXPECT_NEAR(dda, fine, 1e-7 * std::max(1.0, fine)) << "ray " << r;
        // The pieces integrate the same (their mean densities are exact).
        EXPECT_NEAR(g.piecewise_depth(o + t0 * d, d, t1 - t0), fine, 1e-7 * std::max(1.0, fine))
            << "ray " << r;
    }
}

// Two slabs (density a for x < 0, b beyond, as make-smoke --kind slabs writes them), read from
// a file with the reader's padding: along +x the density is a step at x = 0 and at the
// faces x = +-1 after the trilinear ramps, which integrate exactly like the steps, so the
// transmittance is the product exp(-k a La) exp(-k b Lb) to round-off.
TEST(GridMedium, TwoSlabTransmittanceIsTheAnalyticProduct) {
    const double a = 1.0, b = 3.0;
    const int n = 32;
    const std::string path = write_file(
        "slabs.vdb",
        vdb_grid_bytes("density", cube(n, [&](int i, int, int) { return float(i < n / 2 ? a : b); })));
    Medium m;
    m.sigma_s = Rgb(0.2, 0.4, 0.6);
    m.sigma_a = Rgb(0.1);
    m.grid = std::make_shared<const DensityGrid>(read_vdb_grid(path, "density"), glm::dmat4(1.0), path);
    const Rgb k = m.sigma_t();
    const auto expect_tr = [&](glm::dvec3 o, glm::dvec3 d, double dist, double la, double lb) {
        const Rgb tr = m.transmittance(o, d, dist);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(tr[c] / (std::exp(-k[c] * a * la) * std::exp(-k[c] * b * lb)), 1.0, 1e-12)
                << "channel " << c << " from " << o.x << "," << o.y << "," << o.z;
    };
    expect_tr({-3, 0.1, -0.2}, {1, 0, 0}, 6.0, 1.0, 1.0);    // all the way through
    expect_tr({-0.7, 0.3, 0.5}, {1, 0, 0}, 1.2, 0.7, 0.5);   // starting and ending inside
    expect_tr({0.9, -0.5, 0.0}, {-1, 0, 0}, 1.5, 0.6, 0.9);  // backwards
    const glm::dvec3 d = glm::normalize(glm::dvec3(1, 0.3, -0.2));
    const glm::dvec3 o = glm::dvec3(-0.6, -0.3, 0.25);  // stays inside |y|, |z| < 1 - h
    const double dist = 1.4 / d.x;                      // to x = 0.8
    expect_tr(o, d, dist, 0.6 / d.x, 0.8 / d.x);
}

// A ramp rho = R x on [0, 1] (exactly linear: no padding, lattice points at x = i / 64):
// along +x the first real collision has the CDF 1 - exp(-k R t^2 / 2) (no collision with
// probability exp(-k R / 2)). Kolmogorov-Smirnov over the whole distribution: D > 1.95 /
// sqrt(N) happens by chance with probability ~0.1%. Chromatic coefficients check that the
// null-collision weights keep every channel's transmittance.
TEST(GridMedium, DeltaTrackingCollisionDensityInALinearRamp) {
    const double R = 4.0;
    Medium m;
    m.sigma_s = Rgb(0.8);
    m.sigma_a = Rgb(0.2);
    m.grid =
        std::make_shared<const DensityGrid>(make_grid(glm::ivec3(65, 3, 3), 1.0 / 64, glm::dvec3(0.0),
                                                      [&](int i, int, int) { return float(R * i / 64); }),
                                            glm::dmat4(1.0), "ramp");
    const glm::dvec3 o(0, 1.0 / 64, 1.0 / 64), d(1, 0, 0);
    const int n = 100000;
    std::vector<double> t(n);
    for (int i = 0; i < n; ++i) {
        Rng rng(3, uint64_t(i));
        Rgb beta(1.0);
        t[size_t(i)] = delta_track(m, o, d, 1.0, beta, rng);
        EXPECT_EQ(beta, Rgb(1.0));  // grey: no weights
    }
    std::sort(t.begin(), t.end());
    const double kr = R * 1.0;  // sigma_t = 1
    double dmax = 0;
    for (int i = 0; i < n; ++i) {
        const double ti = std::min(t[size_t(i)], 1.0);
        const double cdf = 1 - std::exp(-kr * ti * ti / 2);
        if (t[size_t(i)] > 1) {  // the atom at "no collision"
            dmax = std::max(dmax, std::fabs(double(i) / n - cdf));
            break;
        }
        dmax = std::max({dmax, std::fabs(double(i + 1) / n - cdf), std::fabs(double(i) / n - cdf)});
    }
    EXPECT_LT(dmax, 1.95 / std::sqrt(double(n)));
    EXPECT_GT(t.back(), 1.0);

    // Chromatic: E[beta_c 1{no collision before 1}] = exp(-k_c R / 2).
    m.sigma_s = Rgb(0.5, 1.0, 2.0);
    m.sigma_a = Rgb(0.1);
    Rgb s(0.0), s2(0.0);
    for (int i = 0; i < n; ++i) {
        Rng rng(4, uint64_t(i));
        Rgb beta(1.0);
        if (delta_track(m, o, d, 1.0, beta, rng) > 1) {
            s += beta;
            s2 += beta * beta;
        }
    }
    for (int c = 0; c < 3; ++c) {
        const double mean = s[c] / n, se = std::sqrt((s2[c] / n - mean * mean) / n);
        EXPECT_NEAR(mean, std::exp(-m.sigma_t()[c] * R / 2), 5 * se + 1e-12) << "channel " << c;
    }
}

// mark_blocks flags the blocks within a lattice cell (and the pad) of a box, and no others.
TEST(GridMedium, MarkBlocksFlagsTheBlocksNearABox) {
    // 33^3 lattice points at spacing 1 from 0: 4 blocks of 8 cells per axis.
    const DensityGrid g(make_grid(glm::ivec3(33), 1.0, glm::dvec3(0.0), [](int, int, int) { return 1.f; }),
                        glm::dmat4(1.0), "g");
    ASSERT_EQ(g.block_count(), 64u);
    const auto flags = [&](glm::dvec3 lo, glm::dvec3 hi, double pad) {
        std::vector<uint8_t> f(g.block_count(), 0);
        g.mark_blocks(lo, hi, pad, f);
        std::vector<int> on;
        for (size_t b = 0; b < f.size(); ++b)
            if (f[b]) on.push_back(int(b));
        return on;
    };
    const auto index = [](int i, int j, int k) { return (k * 4 + j) * 4 + i; };
    EXPECT_EQ(flags({10, 10, 10}, {12, 12, 12}, 0), std::vector<int>{index(1, 1, 1)});
    // Within a cell of the faces x = 8 and x = 16: both neighbours.
    EXPECT_EQ(flags({15.5, 10, 10}, {15.5, 12, 12}, 0), (std::vector<int>{index(1, 1, 1), index(2, 1, 1)}));
    EXPECT_EQ(flags({8.5, 10, 10}, {8.5, 12, 12}, 0), (std::vector<int>{index(0, 1, 1), index(1, 1, 1)}));
    // The pad widens the box on every axis.
    EXPECT_EQ(flags({10, 12, 12}, {10, 12, 12}, 2), (std::vector<int>{index(0, 1, 1), index(1, 1, 1)}));
    // Outside the grid: nothing, however near; a huge box: everything.
    EXPECT_TRUE(flags({-5, 10, 10}, {-2.5, 12, 12}, 0).empty());
    EXPECT_EQ(flags({-5, 10, 10}, {-0.5, 12, 12}, 0), std::vector<int>{index(0, 1, 1)});
    EXPECT_EQ(flags(glm::dvec3(-100), glm::dvec3(100), 0).size(), 64u);
}

// delta_track_lazy is delta_track to the surface's distance, number for number, when the
// flags hold the surface's block (as the tracer's marks do), and asks for that distance only
// when a surface could come before the collision: the origin outside the grid, or a touched
// block reached.
TEST(GridMedium, LazyDeltaTrackingIsDeltaTrackingAndAsksOnlyWhenNeeded) {
    Medium m;
    m.sigma_s = Rgb(0.5, 1.0, 2.0);  // chromatic: the null-collision weights must agree too
    m.sigma_a = Rgb(0.1);
    m.grid = std::make_shared<const DensityGrid>(
        cube(32, [](int i, int j, int k) { return float(0.2 + 0.1 * ((i * 7 + j * 3 + k * 5) % 11)); }),
        glm::dmat4(1.0), "g");
    const DensityGrid &g = *m.grid;
    Rng pick(9, 0);
    std::vector<uint8_t> some(g.block_count(), 0);
    for (uint8_t &f : some) f = pick.uniform() < 0.3;
    int asked = 0, not_asked = 0, collided_unasked = 0;
    for (int i = 0; i < 4000; ++i) {
        const bool out = i % 4 == 0;
        const glm::dvec3 o =
            out ? glm::dvec3(-1.5, 0.3, 0.2) : glm::dvec3(1.8 * pick.uniform() - 0.9, 0.1, -0.2);
        const glm::dvec3 d = out ? glm::dvec3(1, 0, 0) : sample_sphere(pick);
        const double surface = 3 * pick.uniform();
        const glm::dvec3 at = o + surface * d;
        for (int w = 0; w < 2; ++w) {
            std::vector<uint8_t> touched = w ? some : std::vector<uint8_t>(g.block_count(), 0);
            g.mark_blocks(at, at, 0.0, touched);
            Rng r1(5, uint64_t(i)), r2(5, uint64_t(i));
            Rgb b1(1.0), b2(1.0);
            int asks = 0;
            const double t1 = delta_track(m, o, d, surface, b1, r1);
            const double t2 = delta_track_lazy(
                m, o, d, &touched,
                [&] {
                    ++asks;
                    return surface;
                },
                b2, r2);
            ASSERT_LE(asks, 1);
            if (out) {
                EXPECT_EQ(asks, 1) << i;
            }
            (asks ? asked : not_asked) += !out;
            collided_unasked += !asks && t2 < HUGE_VAL;
            EXPECT_EQ(t1, t2) << i;
            EXPECT_EQ(b1, b2) << i;
            EXPECT_EQ(r1.uniform(), r2.uniform()) << i;  // the same numbers drawn
        }
    }
    EXPECT_GT(asked, 500);
    EXPECT_GT(not_asked, 500);
    EXPECT_GT(collided_unasked, 500);
}

}  // namespace
}  // namespace vp
