// The splat maths against an independent per-pixel quadrature of the line integral.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "scene/grid_medium.h"
#include "splat/math.h"
#include "splat/test_util.h"
#include "util/test_draws.h"

using namespace vp;
using vp::test::image_error;
using vp::test::quadrature_image;
using vp::test::quadrature_radiance;

namespace {

Gaussian make_gaussian(glm::dvec3 mean, dmat3 rot, glm::dvec3 sd, glm::dvec3 power) {
    Gaussian g;
    g.mean = mean;
    dmat3 s(0.0);
    for (int i = 0; i < 3; ++i) s[i][i] = sd[i] * sd[i];
    g.cov = Sym3::from_mat(rot * s * glm::transpose(rot));
    g.power = power;
    g.weight = 1;
    return g;
}

dmat3 rotation(double ax, double ay, double az) {
    auto rx = dmat3(1, 0, 0, 0, std::cos(ax), std::sin(ax), 0, -std::sin(ax), std::cos(ax));
    auto ry = dmat3(std::cos(ay), 0, -std::sin(ay), 0, 1, 0, std::sin(ay), 0, std::cos(ay));
    auto rz = dmat3(std::cos(az), std::sin(az), 0, -std::sin(az), std::cos(az), 0, 0, 0, 1);
    return rz * ry * rx;
}

}  // namespace

TEST(SplatMath, ExactRayMatchesQuadrature) {
    // Peak in front of, around and behind the camera; with and without extinction; in an
    // unbounded medium and in boxes the ray enters, leaves, or lies in.
    Gaussian g = make_gaussian({0.1, -0.2, -2}, rotation(0.3, 0.7, -0.4), {0.3, 0.1, 0.05}, {1, 2, 3});
    SplatInstance in = make_instance(g);
    vp::test::TestBox boxes[3];
    boxes[1] = {true, {-1, -1, -2.1}, {1, 1, -1.8}};  // a slab through the Gaussian
    boxes[2] = {true, {-1, -1, -9}, {1, 1, -2.05}};   // the far part only
    for (const auto &box : boxes)
        for (double oz : {0.0, -1.9, -2.2, -3.5})
            for (double sig : {0.0, 0.7, 3.0}) {
                Ray r{{0.05, -0.1, oz}, glm::normalize(glm::dvec3(0.02, -0.05, -1))};
                SplatMedium m;
                m.sigma_t = glm::dvec3(sig, 0.5 * sig, 0);
                m.bounded = box.on;
                m.box_min = box.lo;
                m.box_max = box.hi;
                glm::dvec3 want = quadrature_radiance(g, r, m.sigma_t, box);
                glm::dvec3 got = exact_ray_radiance(in, r, m);
                for (int c = 0; c < 3; ++c)
                    EXPECT_NEAR(got[c], want[c], 2e-5 * std::fabs(want[c]) + 1e-9)
                        << "box " << &box - boxes << " oz=" << oz << " sigma=" << sig << " channel " << c;
            }
}

// A single anisotropic Gaussian seen from 100 of its major standard deviations. EWA's affine
// map ignores how the pixel rays fan out over the Gaussian's depth: the error is first order in
// extent / distance (about 1% of the peak at 1/50, measured), so we state < 1% at 1/100 and check
// the order of convergence: doubling the distance must halve the error.
TEST(SplatMath, EwaSingleGaussianFarMatchesAnalytic) {
    Gaussian g = make_gaussian({0.3, -0.2, 0}, rotation(0.5, 1.1, 0.3), {0.1, 0.04, 0.02}, {2, 1, 0.5});
    glm::dvec3 dir = glm::normalize(glm::dvec3(0.2, 0.5, 4));
    double err[2];
    for (int i = 0; i < 2; ++i) {
        double dist = 10.0 * (1 << i);
        Camera cam(g.mean + dist * dir, g.mean, {0, 1, 0}, 17.0 / dist, 48, 40);
        for (double sig : {0.0, 0.4}) {
            SplatMedium med;
            med.sigma_t = {sig, 2 * sig, 0};
            SplatSettings s;
            s.cutoff = 4;
            s.exact_within = 0;
            Image want = quadrature_image(cam, {g}, med.sigma_t);
            Image got = render_splats_cpu(cam, med, make_instances({g}), s);
            auto e = image_error(got, want);
            EXPECT_LT(e.max_rel_peak, 0.01 / (1 << i)) << "distance " << dist << " sigma " << sig;
            EXPECT_LT(std::fabs(e.sum_ratio - 1), 0.002) << "distance " << dist << " sigma " << sig;
            if (sig == 0) err[i] = e.max_rel_peak;
        }
    }
    EXPECT_GT(err[0] / err[1], 1.6);
    EXPECT_LT(err[0] / err[1], 2.4);
}

// The exact path is the closed form per pixel: equal to quadrature everywhere, even with the
// camera inside the Gaussian, where EWA has no meaning.
TEST(SplatMath, ExactPathMatchesAnalyticInside) {
    Gaussian g = make_gaussian({0, 0, 0}, rotation(0.2, 0.4, 0.1), {0.8, 0.5, 0.3}, {1, 1, 1});
    Camera cam({0.1, 0.05, 0.2}, {0, 0, -3}, {0, 1, 0}, 60.0, 32, 24);
    SplatMedium med;
    med.sigma_t = glm::dvec3(0.5);
    SplatSettings s;
    s.cutoff = 4;
    Image want = quadrature_image(cam, {g}, med.sigma_t);
    Image got = render_splats_cpu(cam, med, make_instances({g}), s);
    auto e = image_error(got, want);
    EXPECT_LT(e.max_rel_peak, 1e-6);
}

// The cutoff ellipsoid's silhouette rectangle must contain every pixel the quadrature lights.
// The cutoff ellipsoid's screen rectangle must contain every pixel the quadrature lights, both
// for ellipsoids in front of the camera (tangent planes) and for ones reaching behind the
// camera plane (camera-aligned box), where most are off to the side and must not cover the
// whole image.
TEST(SplatMath, ExactRectangleBoundsTheSilhouette) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1, 1);
    int straddling = 0, partial = 0;
    for (int trial = 0; trial < 16; ++trial) {
        // Drawn in the order g++ evaluated these as one call's arguments (util/test_draws.h).
        const double sx = 0.3 + 0.2 * u(rng);
        const glm::dvec3 r = draw_vec3([&] { return u(rng); });
        const glm::dvec3 m{u(rng), u(rng), u(rng) - 1};
        Gaussian g = make_gaussian(m, rotation(r.x, r.y, r.z), {sx, 0.1, 0.05}, {1, 1, 1});
        Camera cam = trial % 2
                         ? Camera({0, 0, 3}, {0, 0, 0}, {0, 1, 0}, 50.0, 40, 30)
                         : Camera({0.2 * u(rng), 0.2 * u(rng), -1}, {0, 0, -3}, {0, 1, 0}, 50.0, 40, 30);
        SplatSettings s;
        s.cutoff = 3;
        s.exact_within = 1e9;  // force the exact path
        SplatInstance in = make_instance(g);
        SplatFootprint fp = project_splat(cam, SplatMedium{}, in, s);
        double z = glm::dot(g.mean - cam.position, cam.forward);
        bool behind = z - s.cutoff * std::sqrt(g.cov.quad(cam.forward)) <= 0;
        straddling += behind && z + s.cutoff * std::sqrt(g.cov.quad(cam.forward)) > 0;
        partial += behind && fp.path == SplatPath::Exact &&
                   (fp.rect_max.x - fp.rect_min.x) * (fp.rect_max.y - fp.rect_min.y) < 0.9 * 40 * 30;
        Image want = quadrature_image(cam, {g}, glm::dvec3(0.0));
        // docs/method.md §10.4: a ray that misses the cutoff ellipsoid integrates less than
        // e^{-k²/2} / (2 pi sqrt(lambda2 lambda3)) of the normalised Gaussian.
        Eigen3 eig(g.cov);
        double bound = std::exp(-0.5 * s.cutoff * s.cutoff) /
                       (2 * M_PI * std::sqrt(eig.values[0] * eig.values[1])) * kIsotropicPhase;
        for (int y = 0; y < cam.height; ++y)
            for (int x = 0; x < cam.width; ++x) {
                bool inside = fp.path == SplatPath::Exact && x + 0.5 >= fp.rect_min.x &&
                              x + 0.5 <= fp.rect_max.x && y + 0.5 >= fp.rect_min.y &&
                              y + 0.5 <= fp.rect_max.y;
                if (!inside) {
                    EXPECT_LT(want.at(x, y)[0], bound) << "trial " << trial << " pixel " << x << "," << y;
                }
            }
    }
    EXPECT_GE(straddling, 3);  // the case the camera-aligned box is for
    EXPECT_GE(partial, 1);     // ...and it does not always cover the whole image
}

TEST(SplatMath, MediumSegments) {
    SplatMedium m;
    double a, b;
    ASSERT_TRUE(m.segment({{0, 0, 0}, {1, 0, 0}}, a, b));
    EXPECT_EQ(a, 0);
    EXPECT_TRUE(std::isinf(b));
    m.bounded = true;
    m.box_min = {-1, -1, -1};
    m.box_max = {1, 1, 1};
    ASSERT_TRUE(m.segment({{-3, 0, 0}, {1, 0, 0}}, a, b));
    EXPECT_NEAR(a, 2, 1e-12);
    EXPECT_NEAR(b, 4, 1e-12);
    ASSERT_TRUE(m.segment({{0, 0, 0}, glm::normalize(glm::dvec3(0, 1, 1))}, a, b));  // from inside
    EXPECT_EQ(a, 0);
    EXPECT_NEAR(b, std::sqrt(2.0), 1e-12);
    EXPECT_FALSE(m.segment({{2, 2, 2}, glm::normalize(glm::dvec3(1, 1, 1))}, a, b));  // leaving
    EXPECT_FALSE(m.segment({{2, 0, 0}, {0, 1, 0}}, a, b));                            // beside
}

// A box medium the camera looks into, its front face cutting through the Gaussians: they take
// the exact path even from afar (each pixel integrates its own segment), so both settings
// agree with quadrature; one Gaussian well inside the box stays EWA.
TEST(SplatMath, BoxMediumMatchesAnalytic) {
    std::vector<Gaussian> gs = {
        make_gaussian({0, 0, 0}, rotation(0.2, 0.4, 0.1), {0.05, 0.03, 0.02}, {1, 1, 1}),
        make_gaussian({0.06, 0.02, 0.04}, rotation(0.9, 0.1, 0.4), {0.04, 0.02, 0.02}, {2, 1, 1}),
        make_gaussian({-0.05, -0.03, -0.5}, rotation(0.3, 0.3, 0.3), {0.03, 0.02, 0.01}, {1, 2, 1})};
    SplatMedium med;
    med.sigma_t = {0.3, 0.6, 1.2};
    med.bounded = true;
    med.box_min = {-1, -1, -1};
    med.box_max = {1, 1, 0.03};  // the front face cuts the Gaussians
    vp::test::TestBox box{true, med.box_min, med.box_max};
    SplatSettings s;
    s.cutoff = 5;
    Camera far({0.3, 0.4, 10}, {0.02, 0.01, 0}, {0, 1, 0}, 1.3, 40, 32);
    s.exact_within = 0;
    auto ins = make_instances(gs);
    EXPECT_EQ(project_splat(far, med, ins[0], s).path, SplatPath::EwaCut);
    EXPECT_EQ(project_splat(far, med, ins[1], s).path, SplatPath::EwaCut);
    EXPECT_EQ(project_splat(far, med, ins[2], s).path, SplatPath::Ewa);
    auto e = image_error(render_splats_cpu(far, med, ins, s), quadrature_image(far, gs, med.sigma_t, box));
    EXPECT_LT(e.max_rel_peak, 0.003);  // EWA's first-order error on the third
    EXPECT_LT(e.rel_l1, 0.003);
    s.exact_within = INFINITY;
    e = image_error(render_splats_cpu(far, med, make_instances(gs), s),
                    quadrature_image(far, gs, med.sigma_t, box));
    EXPECT_LT(e.max_rel_peak, 1e-4);
}

TEST(SplatMath, BlurPreservesTheSplatIntegral) {
    Gaussian g = make_gaussian({0, 0, 0}, rotation(0.5, 0.2, 0.1), {0.02, 0.01, 0.005}, {1, 1, 1});
    Camera cam({0, 0, 6}, {0, 0, 0}, {0, 1, 0}, 3.0, 64, 64);
    SplatSettings s;
    s.cutoff = 5;
    s.exact_within = 0;
    auto total = [&](double blur) {
        s.blur = blur;
        Image im = render_splats_cpu(cam, SplatMedium{}, make_instances({g}), s);
        double sum = 0;
        for (float v : im.rgb) sum += v;
        return sum;
    };
    double sharp = total(0), blurred = total(1.0);
    EXPECT_NEAR(blurred / sharp, 1.0, 2e-3);
}

namespace {

// A grid over [-1, 1]^3 of n lattice points a side, density f(z) at each lattice point.
std::shared_ptr<const DensityGrid> z_grid(int n, double (*f)(double)) {
    VoxelGrid v;
    v.dims = glm::ivec3(n);
    const double h = 2.0 / (n - 1);
    v.index_to_world = glm::dmat4(h);
    v.index_to_world[3] = glm::dvec4(-1, -1, -1, 1);
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) v.values.push_back(float(f(-1 + k * h)));
    return std::make_shared<const DensityGrid>(v, glm::dmat4(1.0), "test");
}

std::vector<Gaussian> grid_gaussians() {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1, 1), a(0, 3);
    std::vector<Gaussian> gs;
    // One draw per statement: the order of arguments' evaluation is unspecified, and g++ and
    // clang++ would draw different Gaussians.
    const auto three = [&](std::uniform_real_distribution<double> &d) {
        const double x = d(rng), y = d(rng), z = d(rng);
        return glm::dvec3(x, y, z);
    };
    for (int i = 0; i < 40; ++i) {
        const glm::dvec3 mean = 0.6 * three(u), angles = three(a);
        const double c0 = u(rng), c2 = u(rng);
        gs.push_back(make_gaussian(mean, rotation(angles.x, angles.y, angles.z), {0.12, 0.06, 0.03},
                                   {1 + c0, 1.5, 1 - 0.5 * c2}));
    }
    return gs;
}

double relmse(const Image &a, const Image &b) {
    double num = 0, den = 0;
    for (size_t i = 0; i < a.rgb.size(); ++i) {
        num += (double(a.rgb[i]) - b.rgb[i]) * (double(a.rgb[i]) - b.rgb[i]);
        den += double(b.rgb[i]) * b.rgb[i];
    }
    return num / den;
}

}  // namespace

// A grid of constant density (0.75: exact in float) is the homogeneous medium of 0.75 sigma_t
// in a box: every path (EWA, EWA cut by the box, exact) splats the same image up to the
// round-off of the grid's optical depth, Gaussians in the box, across its faces, and in front
// of or behind it (their tails in the box). Near the camera and from afar.
TEST(SplatMath, ConstantGridSplatsLikeHomogeneous) {
    SplatMedium grid, homo;
    grid.grid = z_grid(9, [](double) { return 0.75; });
    grid.sigma_t = {0.8, 1.6, 2.4};
    homo.sigma_t = 0.75 * grid.sigma_t;
    for (SplatMedium *m : {&grid, &homo}) {  // a box smaller than the grid: some Gaussians lie outside
        m->bounded = true;
        m->box_min = glm::dvec3(-0.45, -0.5, -0.4);
        m->box_max = glm::dvec3(0.5, 0.45, 0.3);
    }
    const std::vector<SplatInstance> ins = make_instances(grid_gaussians());
    SplatSettings s;
    s.cutoff = 4;
    s.exact_within = 3;
    for (const Camera &cam : {Camera({0.3, 0.2, 5}, {0, 0, 0}, {0, 1, 0}, 30.0, 48, 40),
                              Camera({0.1, -0.1, 0.5}, {0, 0, -1}, {0, 1, 0}, 80.0, 48, 40)}) {
        int paths[4] = {0, 0, 0, 0};
        for (const auto &in : ins) paths[int(project_splat(cam, homo, in, s).path)]++;
        EXPECT_GT(paths[int(SplatPath::Ewa)] + paths[int(SplatPath::EwaCut)], 5);
        const Image want = render_splats_cpu(cam, homo, ins, s);
        EXPECT_LT(relmse(render_splats_cpu(cam, grid, ins, s), want), 1e-20);
        // The near camera sits inside the box: the exact path draws the Gaussians around it.
        if (cam.position.z < 1) {
            EXPECT_GT(paths[int(SplatPath::Exact)], 3);
        }
    }
}

// Two slabs, density 0.2 in front (z > 0) and 2.5 behind, a one-cell linear ramp between
// (|z| < 1/16): against quadrature of the same Gaussians through the grid's own trilinear
// density. A splat takes the grid's transmittance at its mean and the mean density over +-1 sd
// along the ray, linearly. Gaussians clear of the ramp see an exactly linear optical depth:
// the exact path agrees to 3e-4 of the peak (measured; its pixels' rays enter the box at
// other depths than the ray through the mean, and that difference is charged at the local
// sigma), EWA within its first-order error (0.7%). Where the ramp crosses a Gaussian the
// density's jump within it is what the linear model misses (measured on these: 2.5% of the
// peak exact, 2.6% EWA; L1 0.5% and 1.4%).
TEST(SplatMath, TwoSlabGridMatchesQuadrature) {
    SplatMedium m;
    m.grid = z_grid(17, [](double z) { return z > 0 ? 0.2 : 2.5; });
    m.sigma_t = {0.6, 1.0, 1.4};
    m.bounded = true;
    m.grid->bounds(m.box_min, m.box_max);
    const vp::test::TestBox box{true, m.box_min, m.box_max};
    std::vector<Gaussian> all = grid_gaussians(), clear;
    for (const Gaussian &g : all)
        if (std::fabs(g.mean.z) - 4 * std::sqrt(g.cov.zz) > 1.0 / 16) clear.push_back(g);
    ASSERT_GT(clear.size(), 8u);
    ASSERT_LT(clear.size(), all.size() - 8);
    const Camera cam({0.4, 0.3, 6}, {0, 0, 0}, {0, 1, 0}, 16.0, 40, 32);
    const auto density = [&](const glm::dvec3 &p) { return m.grid->density(p); };
    const auto quadrature = [&](const std::vector<Gaussian> &gs) {
        Image want(cam.width, cam.height);
        for (int y = 0; y < cam.height; ++y)
            for (int x = 0; x < cam.width; ++x) {
                const Ray r = cam.ray(x + 0.5, y + 0.5);
                const auto depth = [&](double a, double b) { return m.grid->optical_depth(r.o, r.d, a, b); };
                glm::dvec3 v(0.0);
                for (const Gaussian &g : gs)
                    v += vp::test::quadrature_radiance_grid(g, r, m.sigma_t, box, density, depth);
                for (int c = 0; c < 3; ++c) want.at(x, y)[c] = float(v[c]);
            }
        return want;
    };
    const Image want_all = quadrature(all), want_clear = quadrature(clear);
    SplatSettings s;
    s.cutoff = 5;
    for (double within : {0.0, double(INFINITY)}) {
        s.exact_within = within;
        auto e = image_error(render_splats_cpu(cam, m, make_instances(clear), s), want_clear);
        EXPECT_LT(e.max_rel_peak, within > 0 ? 5e-4 : 0.01) << "clear of the ramp, exact within " << within;
        e = image_error(render_splats_cpu(cam, m, make_instances(all), s), want_all);
        EXPECT_LT(e.max_rel_peak, 0.035) << "exact within " << within;
        EXPECT_LT(e.rel_l1, 0.02) << "exact within " << within;
    }
    // The grid matters: the medium at either slab's density is far off.
    SplatMedium homo = m;
    homo.grid = nullptr;
    for (double rho : {0.2, 2.5}) {
        homo.sigma_t = rho * m.sigma_t;
        EXPECT_GT(image_error(render_splats_cpu(cam, homo, make_instances(all), s), want_all).rel_l1, 0.1)
            << rho;
    }
}
