// The OpenGL splat renderer (headless EGL, llvmpipe here) against the CPU mirror of its maths
// and against an independent per-pixel quadrature of the line integral.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "splat/context.h"
#include "splat/renderer.h"
#include "splat/test_util.h"
#include "util/test_draws.h"

using namespace vp;
using vp::test::image_error;
using vp::test::quadrature_image;

namespace {

// One context for the whole test binary, deliberately never destroyed: tearing Mesa down
// (eglTerminate) is what leaves LeakSanitizer noise behind (docs/building.md §5.10).
HeadlessGl &gl() {
    static HeadlessGl *ctx = new HeadlessGl();
    return *ctx;
}

Gaussian random_gaussian(std::mt19937 &rng, double spread, double size) {
    std::uniform_real_distribution<double> u(-1, 1), pos(0.2, 1);
    Gaussian g;
    g.mean = spread * draw_vec3([&] { return u(rng); });
    dmat3 a = draw_dmat3([&] { return u(rng); });
    g.cov = Sym3::from_mat(a * glm::transpose(a) * (size * size)) + Sym3::identity(0.05 * size * size);
    g.power = {pos(rng), pos(rng), pos(rng)};
    g.weight = 1;
    return g;
}

Image render_gl(const Camera &cam, const SplatMedium &m, const std::vector<Gaussian> &gs,
                const SplatSettings &s, SplatTarget target = SplatTarget::Float32,
                SplatProjection projection = SplatProjection::Auto) {
    gl();
    SplatRenderer r(projection);
    r.set_gaussians(make_instances(gs));
    r.resize(cam.width, cam.height, target);
    r.render(cam, m, s);
    return r.read_image();
}

}  // namespace

TEST(SplatGl, ContextIsCoreProfile) {
    const GlInfo &i = gl().info();
    EXPECT_NE(i.version.find("Core Profile"), std::string::npos) << i.summary();
    EXPECT_GE(std::atof(i.version.c_str()), 3.3) << i.summary();
}

// The shaders are the float mirror of splat_math.cpp: same decisions (EWA, EWA cut, exact, culled),
// same values (measured 4e-6 of the peak). Cutoff 5 keeps quad-edge pixels (where float and double
// may round a pixel centre to different sides) below e^{-12.5} of a splat's peak; the bound below
// is float rounding in the amplitude's exponent and in the exact path's erfcx.
TEST(SplatGl, MatchesCpuMirrorOnBothPaths) {
    std::mt19937 rng(11);
    std::vector<Gaussian> gs;
    for (int i = 0; i < 150; ++i) gs.push_back(random_gaussian(rng, 1.0, 0.12));
    for (int i = 0; i < 4; ++i) gs.push_back(random_gaussian(rng, 0.3, 0.4));  // around the camera
    Camera cam({0.2, 0.1, 0.3}, {0, 0, -2}, {0, 1, 0}, 70.0, 96, 64);
    SplatMedium m;
    m.sigma_t = {0.4, 0.8, 0.2};
    m.bounded = true;
    m.box_min = {-1.5, -1.5, -1.2};
    m.box_max = {1.5, 1.5, 0.6};
    SplatSettings s;
    s.cutoff = 5;
    s.exact_within = 3;
    s.blur = 0.25;
    s.multires = 0;  // the CPU reference evaluates every splat at full resolution
    int paths[4] = {0, 0, 0, 0};
    for (const auto &in : make_instances(gs)) paths[int(project_splat(cam, m, in, s).path)]++;
    ASSERT_GT(paths[int(SplatPath::Ewa)], 20);
    ASSERT_GT(paths[int(SplatPath::Exact)], 2);
    ASSERT_GT(paths[int(SplatPath::Culled)], 5);
    ASSERT_GT(paths[int(SplatPath::EwaCut)], 2);  // the box's faces cut some
    Image want = render_splats_cpu(cam, m, make_instances(gs), s);
    for (SplatProjection p : {SplatProjection::Gpu, SplatProjection::Cpu}) {
        Image got = render_gl(cam, m, gs, s, SplatTarget::Float32, p);
        auto e = image_error(got, want);
        EXPECT_LT(e.max_rel_peak, 5e-5) << (p == SplatProjection::Gpu ? "GPU" : "CPU") << " projection";
        EXPECT_LT(e.rel_l1, 1e-4) << (p == SplatProjection::Gpu ? "GPU" : "CPU") << " projection";
    }
}

// The single-Gaussian test on the GPU path: EWA from 100 major standard deviations
// (first-order error, < 1% of the peak; see SplatMath.EwaSingleGaussianFarMatchesAnalytic),
// in a medium, against per-pixel quadrature of the exact line integral.
TEST(SplatGl, SingleGaussianFarMatchesAnalytic) {
    Gaussian g;
    g.mean = {0.3, -0.2, 0.1};
    g.cov = {0.008, 0.003, -0.001, 0.004, 0.0015, 0.002};
    g.power = {2, 1, 0.5};
    Eigen3 eig(g.cov);
    double dist = 100 * std::sqrt(eig.values[2]);
    Camera cam(g.mean + dist * glm::normalize(glm::dvec3(0.3, 0.4, 1)), g.mean, {0, 1, 0}, 3.0, 64, 48);
    SplatMedium m;
    m.sigma_t = {0.05, 0.1, 0.0};
    SplatSettings s;
    s.cutoff = 4;
    Image want = quadrature_image(cam, {g}, m.sigma_t);
    for (SplatProjection p : {SplatProjection::Gpu, SplatProjection::Cpu}) {
        auto e = image_error(render_gl(cam, m, {g}, s, SplatTarget::Float32, p), want);
        EXPECT_LT(e.max_rel_peak, 0.01);
        EXPECT_LT(std::fabs(e.sum_ratio - 1), 0.002);
    }
}

// With exact_within = infinity every Gaussian takes the per-pixel closed form: the image is
// the exact line integral even with the camera inside the Gaussian.
TEST(SplatGl, ExactModeMatchesAnalyticInside) {
    Gaussian g;
    g.mean = {0, 0, 0};
    g.cov = {0.5, 0.1, 0.05, 0.3, -0.02, 0.2};
    g.power = {1, 1, 1};
    Camera cam({0.1, 0.05, 0.2}, {0, 0, -3}, {0, 1, 0}, 60.0, 48, 32);
    SplatMedium m;
    m.sigma_t = {0.5, 1.0, 2.0};
    SplatSettings s;
    s.cutoff = 4;
    s.exact_within = INFINITY;
    Image want = quadrature_image(cam, {g}, m.sigma_t);
    for (SplatProjection p : {SplatProjection::Gpu, SplatProjection::Cpu}) {
        auto e = image_error(render_gl(cam, m, {g}, s, SplatTarget::Float32, p), want);
        EXPECT_LT(e.max_rel_peak, 1e-5);
    }
}

Image render_gl_counting(const Camera &cam, const SplatMedium &m, const std::vector<Gaussian> &gs,
                         const SplatSettings &s, SplatProjection p, double &fragments) {
    gl();
    SplatRenderer r(p);
    r.set_gaussians(make_instances(gs));
    r.resize(cam.width, cam.height);
    r.render(cam, m, s);
    fragments = r.read_fragment_count();
    return r.read_image();
}

// Splats drawn at 1/2, 1/4, 1/8 resolution, less the upsampling cascade's blur, and added back
// by cubic B-spline upsampling. A lone splat at a level's narrowest (its minor standard
// deviation multires coarse texels) errs by about 6 / (2 pi multires)⁴ of its peak (how it sits
// on the coarse grid; 0.4% at 1, measured 0.42%): the sweep of sizes crosses levels 1 to 3.
// Bilinear upsampling without taking the blur out erred by 12% there, with it by 6%. A dense
// mixture errs far less, and the fragments shaded drop by more than 4x. Cutoff 5: the full-
// resolution reference's own truncation edge (1.1% of the peak at cutoff 3) stays out of it.
TEST(SplatGl, MultiresolutionAgreesWithFullResolution) {
    Camera cam({0.3, 0.5, 4}, {0, 0, 0}, {0, 1, 0}, 20.0, 160, 120);
    SplatMedium m;
    m.sigma_t = {0.2, 0.3, 0.4};
    SplatSettings full, multi;
    full.multires = 0;
    full.cutoff = multi.cutoff = 5;
    for (SplatProjection p : {SplatProjection::Gpu, SplatProjection::Cpu}) {
        const char *name = p == SplatProjection::Gpu ? "GPU" : "CPU";
        for (double multires : {1.0, 2.0}) {
            multi.multires = multires;
            double worst = 0, bound = 1.5 * 6 / std::pow(2 * M_PI * multires, 4);
            int coarse = 0;
            for (double sc = 0.048; sc < 0.3; sc *= 1.2) {
                Gaussian g;
                g.mean = {0.1, -0.05, 0};
                g.cov = Sym3{sc * sc, 0.3 * sc * sc, 0, 0.5 * sc * sc, 0.1 * sc * sc, 0.7 * sc * sc};
                g.power = {1, 1, 1};
                double f_multi, f_full;
                auto e = image_error(render_gl_counting(cam, m, {g}, multi, p, f_multi),
                                     render_gl_counting(cam, m, {g}, full, p, f_full));
                worst = std::max(worst, e.max_rel_peak);
                EXPECT_NEAR(e.sum_ratio, 1, 1e-3) << name << " size " << sc;
                coarse += f_multi < 0.5 * f_full;
            }
            EXPECT_LT(worst, bound) << name << " multires " << multires;
            EXPECT_GE(coarse, multires == 1 ? 9 : 5) << name << ": the splats must take coarse levels";
        }
    }
    std::mt19937 rng(21);
    std::vector<Gaussian> dense;
    for (int i = 0; i < 300; ++i) dense.push_back(random_gaussian(rng, 1.0, 0.25));
    full.cutoff = multi.cutoff = 3;
    multi.multires = 1;
    for (SplatProjection p : {SplatProjection::Gpu, SplatProjection::Cpu}) {
        const char *name = p == SplatProjection::Gpu ? "GPU" : "CPU";
        double f_multi, f_full;
        auto e = image_error(render_gl_counting(cam, m, dense, multi, p, f_multi),
                             render_gl_counting(cam, m, dense, full, p, f_full));
        EXPECT_LT(e.max_rel_peak, 3e-3) << name;
        EXPECT_LT(e.rel_l1, 1e-3) << name;
        EXPECT_NEAR(e.sum_ratio, 1, 1e-3) << name;
        EXPECT_GT(f_full, 4 * f_multi) << name;
    }
}

// Tail trimming: quads shrunk to where each splat falls below tail of white (a mixture over
// three decades of power). The shaders' trimmed_cutoff mirrors the CPU's (GPU projection),
// the CPU projection packs it, the fragments drop, and the image stays within a few tails of
// white of the untrimmed one with the same sum. Cutoff 5: see MatchesCpuMirrorOnBothPaths.
TEST(SplatGl, TailTrimmingMirrorsCpuAndStaysBelowWhite) {
    std::mt19937 rng(17);
    std::vector<Gaussian> gs;
    for (int i = 0; i < 400; ++i) {
        Gaussian g = random_gaussian(rng, 1.0, 0.08);
        g.power *= std::pow(10.0, -3.0 * std::uniform_real_distribution<double>(0, 1)(rng));
        gs.push_back(g);
    }
    Camera cam({0.2, 0.3, 5}, {0, 0, 0}, {0, 1, 0}, 40.0, 128, 96);
    SplatMedium m;
    m.sigma_t = {0.1, 0.2, 0.3};
    SplatSettings plain;
    plain.multires = 0;
    plain.tail = 0;
    plain.cutoff = 5;
    Image want = render_splats_cpu(cam, m, make_instances(gs), plain);
    SplatSettings trim = plain;
    trim.tail = 1e-4;
    trim.reference = 1.0 / auto_exposure(want);
    int trimmed = 0;
    for (const auto &in : make_instances(gs)) trimmed += project_splat(cam, m, in, trim).cutoff < 5;
    EXPECT_GT(trimmed, 100);
    Image cpu = render_splats_cpu(cam, m, make_instances(gs), trim);
    for (SplatProjection p : {SplatProjection::Gpu, SplatProjection::Cpu}) {
        const char *name = p == SplatProjection::Gpu ? "GPU" : "CPU";
        double f_trim, f_plain;
        auto e = image_error(render_gl_counting(cam, m, gs, trim, p, f_trim), cpu);
        // Quad-edge pixels, where float and double round a pixel centre to different sides,
        // differ by up to an edge value (measured 0.9 tail of white); untrimmed GL would
        // differ by 1.9e-4 in L1 (the trimming's own effect below), measured here 2e-6.
        EXPECT_LT(e.max_abs, 2 * trim.tail * trim.reference) << name;
        EXPECT_LT(e.rel_l1, 2e-5) << name;
        render_gl_counting(cam, m, gs, plain, p, f_plain);
        EXPECT_LT(f_trim, 0.8 * f_plain) << name;
    }
    // Against the untrimmed image: measured 3.3 tail of white at most (the dropped tails and
    // their mass moved inwards, of the few splats overlapping a pixel), 1.9e-4 in L1; the
    // renormalisation keeps the sum.
    auto e = image_error(cpu, want);
    EXPECT_GT(e.max_abs, 0);
    EXPECT_LT(e.max_abs, 5 * trim.tail * trim.reference);
    EXPECT_LT(e.rel_l1, 5e-4);
    EXPECT_NEAR(e.sum_ratio, 1, 1e-4);
}

TEST(SplatGl, HalfFloatTargetAgreesWithinHalfPrecision) {
    std::mt19937 rng(5);
    std::vector<Gaussian> gs;
    for (int i = 0; i < 60; ++i) gs.push_back(random_gaussian(rng, 1.0, 0.1));
    Camera cam({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 40.0, 64, 64);
    SplatSettings s;
    Image full = render_gl(cam, SplatMedium{}, gs, s, SplatTarget::Float32);
    Image half = render_gl(cam, SplatMedium{}, gs, s, SplatTarget::Float16);
    auto e = image_error(half, full);
    EXPECT_GT(e.max_abs, 0);  // it really is a different format
    EXPECT_LT(e.rel_l1, 2e-3);
}

TEST(SplatGl, RepeatedFramesAreIdentical) {
    std::mt19937 rng(9);
    std::vector<Gaussian> gs;
    for (int i = 0; i < 40; ++i) gs.push_back(random_gaussian(rng, 1.0, 0.1));
    Camera cam({0, 1, 5}, {0, 0, 0}, {0, 1, 0}, 40.0, 32, 32);
    gl();
    SplatRenderer r;
    r.set_gaussians(make_instances(gs));
    r.resize(32, 32);
    r.render(cam, SplatMedium{}, SplatSettings{});
    Image a = r.read_image();
    r.render(cam, SplatMedium{}, SplatSettings{});
    EXPECT_EQ(a.rgb, r.read_image().rgb);
    // Alpha counts the fragments shaded: at least one per lit pixel.
    size_t lit = 0;
    for (size_t i = 0; i < a.rgb.size(); i += 3) lit += a.rgb[i] > 0;
    EXPECT_GE(r.read_fragment_count(), double(lit));
}

// A grid medium on both GL projections against the CPU mirror (the SplatLocals reach the
// shaders as the CPU uses them: per instance on the GPU projection, in the records on the CPU
// one), and a constant grid against the homogeneous medium. Two slabs along the view
// (density 0.3 in front of z = 0, 2 behind) and an HG-free colour medium; EWA, cut and
// exact splats as in MatchesCpuMirrorOnBothPaths.
TEST(SplatGl, GridMediumMatchesCpuMirrorAndConstantGridIsHomogeneous) {
    std::mt19937 rng(11);
    std::vector<Gaussian> gs;
    for (int i = 0; i < 150; ++i) gs.push_back(random_gaussian(rng, 1.0, 0.12));
    for (int i = 0; i < 4; ++i) gs.push_back(random_gaussian(rng, 0.3, 0.4));
    const Camera cam({0.2, 0.1, 0.3}, {0, 0, -2}, {0, 1, 0}, 70.0, 96, 64);
    SplatSettings s;
    s.cutoff = 5;
    s.blur = 0.25;
    s.multires = 0;
    const auto grid_of = [](float front, float back) {
        VoxelGrid v;
        v.dims = glm::ivec3(13);
        v.index_to_world = glm::dmat4(0.25);
        v.index_to_world[3] = glm::dvec4(-1.5, -1.5, -1.5, 1);
        for (int k = 0; k < 13; ++k)
            for (int j = 0; j < 13; ++j)
                for (int i = 0; i < 13; ++i) v.values.push_back(-1.5 + 0.25 * k > 0 ? front : back);
        return std::make_shared<const DensityGrid>(v, glm::dmat4(1.0), "test");
    };
    SplatMedium m;
    m.sigma_t = {0.4, 0.8, 0.2};
    m.bounded = true;
    m.box_min = {-1.5, -1.5, -1.2};
    m.box_max = {1.5, 1.5, 0.6};
    m.grid = grid_of(0.3f, 2.0f);
    const Image want = render_splats_cpu(cam, m, make_instances(gs), s);
    SplatMedium homo = m;
    homo.grid = nullptr;
    homo.sigma_t = 0.75 * m.sigma_t;
    SplatMedium constant = m;
    constant.grid = grid_of(0.75f, 0.75f);
    const Image want_homo = render_splats_cpu(cam, homo, make_instances(gs), s);
    for (SplatProjection p : {SplatProjection::Gpu, SplatProjection::Cpu}) {
        const char *name = p == SplatProjection::Gpu ? "GPU" : "CPU";
        auto e = image_error(render_gl(cam, m, gs, s, SplatTarget::Float32, p), want);
        EXPECT_LT(e.max_rel_peak, 5e-5) << name << " projection";
        EXPECT_LT(e.rel_l1, 1e-4) << name << " projection";
        e = image_error(render_gl(cam, constant, gs, s, SplatTarget::Float32, p), want_homo);
        EXPECT_LT(e.max_rel_peak, 5e-5) << name << " projection, constant grid";
        EXPECT_LT(e.rel_l1, 1e-4) << name << " projection, constant grid";
    }
    EXPECT_GT(image_error(want_homo, want).rel_l1, 0.1);  // the slabs differ from the constant
}
