#include "render/lod.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "scene/camera.h"
#include "scene/medium.h"
#include "util/rng.h"
#include "util/sampling.h"
#include "util/vmf.h"
#include "tree/hierarchy.h"
#include "render/test_phase_lobe_series.h"
#include "util/test_draws.h"

using namespace vp;

namespace {
Gmm clustered_gmm(size_t k, uint64_t seed) {
    // Gaussians scattered along a few filaments: structure at several scales.
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1), pos(0.1, 1);
    std::normal_distribution<double> n(0, 1);
    Gmm m;
    for (size_t i = 0; i < k; ++i) {
        Gaussian g;
        double s = u(rng);
        int f = int(i % 4);
        g.mean = glm::dvec3(s, 0.3 * std::sin(3 * s + f), 0.25 * f - 0.4) +
                 0.03 * draw_vec3([&] { return n(rng); });
        dmat3 a = draw_dmat3([&] { return u(rng); });
        g.cov = Sym3::from_mat(a * glm::transpose(a)) * 2e-4 + Sym3::identity(2e-5);
        g.power = draw_vec3([&] { return pos(rng); }) / double(k);
        g.weight = 1.0 / double(k);
        m.components.push_back(g);
    }
    return m;
}

// Segments of the eye rays: `sub` x `sub` per pixel, pixel by pixel.
std::vector<MediumSegment> camera_segments(const Camera &cam, const glm::dvec3 &sigma, double length,
                                           int sub = 1) {
    std::vector<MediumSegment> v;
    for (int y = 0; y < cam.height; ++y)
        for (int x = 0; x < cam.width; ++x)
            for (int j = 0; j < sub * sub; ++j) {
                Ray r = cam.ray(x + (j % sub + 0.5) / sub, y + (j / sub + 0.5) / sub);
                MediumSegment s;
                s.o = r.o;
                s.d = r.d;
                s.length = length;
                s.sigma_t = sigma;
                v.push_back(s);
            }
    return v;
}

double luminance(const glm::dvec3 &v) { return (v.x + v.y + v.z) / 3; }
}  // namespace

TEST(Lod, EveryThresholdZeroEqualsBruteForce) {
    Gmm gmm = clustered_gmm(800, 1);
    GmmTree tree = build_hierarchy(gmm, HierarchyOptions());
    Camera cam({0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 40, 24, 16);
    BruteForceGmm brute(gmm.components);
    LodOptions opt;
    opt.kappa = 0;
    opt.tau_t = 0;
    opt.use_boxes = false;
    opt.pixel_solid_angle = cam.pixel_solid_angle();
    LodTree lod(tree, opt);
    for (const auto &s : camera_segments(cam, glm::dvec3(0.3, 0.5, 0.7), 6.0)) {
        EstimatorStats a, b;
        glm::dvec3 lb = brute.radiance(s, a), ll = lod.radiance(s, b);
        EXPECT_NEAR(glm::length(lb - ll), 0.0, 1e-12 * glm::length(lb) + 1e-300);
        EXPECT_EQ(b.integrals, gmm.components.size());
    }
}

TEST(Lod, BoxCullingErrorIsBoundedByTheRadianceThreshold) {
    Gmm gmm = clustered_gmm(800, 2);
    HierarchyOptions hopt;
    hopt.eps_radiance = 1e-9;
    GmmTree tree = build_hierarchy(gmm, hopt);
    Camera cam({0.2, 0.1, 3}, {0, 0, 0}, {0, 1, 0}, 50, 24, 16);
    BruteForceGmm brute(gmm.components);
    LodOptions opt;
    opt.kappa = 0;
    opt.tau_t = 0;
    LodTree lod(tree, opt);
    uint64_t evaluated = 0, n = 0;
    for (const auto &s : camera_segments(cam, glm::dvec3(0.2), 8.0)) {
        EstimatorStats a, b;
        glm::dvec3 lb = brute.radiance(s, a), ll = lod.radiance(s, b);
        // Each skipped leaf gives < eps; the traversal evaluates leaves only.
        for (int c = 0; c < 3; ++c) {
            EXPECT_LE(ll[c], lb[c] * (1 + 1e-12));
            EXPECT_GE(ll[c], lb[c] - double(gmm.components.size()) * 1e-9);
        }
        evaluated += b.integrals;
        ++n;
    }
    // ... and culling must actually cull.
    EXPECT_LT(double(evaluated) / double(n), 0.5 * double(gmm.components.size()));
}

TEST(Lod, SolidAngleCriterionStaysCloseToBruteForceAndVisitsFewNodes) {
    // Low resolution, so the solid-angle criterion replaces many subtrees; 8x8 samples a
    // pixel, because below a pixel only the pixel's average is meaningful (at 1 sample a
    // pixel both images alias, differently).
    Gmm gmm = clustered_gmm(1000, 3);
    GmmTree tree = build_hierarchy(gmm, HierarchyOptions());
    Camera cam({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 35, 16, 12);
    BruteForceGmm brute(gmm.components);
    LodOptions opt, no_solid;
    opt.pixel_solid_angle = cam.pixel_solid_angle();
    opt.kappa = 0.25;  // criterion 2 on (it is off by default)
    no_solid.kappa = 0;
    LodTree lod(tree, opt), boxes_only(tree, no_solid);
    const int sub = 8;
    double se = 0, ref = 0;
    uint64_t evaluated = 0, evaluated_boxes = 0, n = 0;
    auto segs = camera_segments(cam, glm::dvec3(0.1), 10.0, sub);
    for (size_t p = 0; p < segs.size(); p += sub * sub) {
        glm::dvec3 lb(0.0), ll(0.0);
        for (size_t j = p; j < p + sub * sub; ++j) {
            EstimatorStats a, b, c;
            lb += brute.radiance(segs[j], a);
            ll += lod.radiance(segs[j], b);
            boxes_only.radiance(segs[j], c);
            evaluated += b.integrals;
            evaluated_boxes += c.integrals;
            ++n;
        }
        se += std::pow(luminance(lb - ll), 2);
        ref += std::pow(luminance(lb), 2);
    }
    EXPECT_LT(se / ref, 5e-3);  // relative MSE of the pixel averages (measured 3.4e-3)
    EXPECT_LT(double(evaluated) / double(n), 0.01 * double(gmm.components.size()));
    EXPECT_LT(evaluated, evaluated_boxes * 3 / 4);  // the solid-angle criterion does something
}

TEST(Lod, AttenuationCriterionStopsBehindOpticallyThickMedium) {
    // The camera sits just in front of the filaments inside a thick medium: the far ones lie
    // behind an optical depth of 3 and more.
    Gmm gmm = clustered_gmm(2000, 4);
    GmmTree tree = build_hierarchy(gmm, HierarchyOptions());
    Camera cam({0, 0, 0.5}, {0, 0, 0}, {0, 1, 0}, 90, 16, 12);
    LodOptions thin, thick;
    thin.kappa = thick.kappa = 0;
    thin.tau_t = 0;
    thick.tau_t = 0.05;
    LodTree a(tree, thin), b(tree, thick);
    BruteForceGmm brute(gmm.components);
    uint64_t na = 0, nb = 0;
    double se = 0, ref = 0;
    for (const auto &s : camera_segments(cam, glm::dvec3(4.0), 8.0)) {
        EstimatorStats sa, sb, sc;
        a.radiance(s, sa);
        glm::dvec3 lb = b.radiance(s, sb), lr = brute.radiance(s, sc);
        na += sa.integrals;
        nb += sb.integrals;
        se += std::pow(luminance(lb - lr), 2);
        ref += std::pow(luminance(lr), 2);
    }
    EXPECT_LT(nb, na);
    EXPECT_LT(se / ref, 1e-2);
}

TEST(Lod, SingleGaussianRendersToItsAnalyticImage) {
    // A pinhole image of one Gaussian in vacuum-like medium (sigma_t = 0, rays to infinity):
    // each pixel is f c times the 2D marginal density at the ray's crossing point.
    Gaussian g;
    g.mean = glm::dvec3(0.3, -0.2, 0);
    g.cov = Sym3{0.04, 0.01, 0.0, 0.02, -0.005, 0.09};
    g.power = glm::dvec3(1.0, 0.5, 0.25);
    g.weight = 1;
    Gmm gmm;
    gmm.components = {g};
    GmmTree tree = build_hierarchy(gmm, HierarchyOptions());
    // Far enough that the Gaussian's mass behind the camera is negligible (exp(-1000)).
    Camera cam({0, 0, 30}, {0, 0, 0}, {0, 1, 0}, 4, 32, 24);
    BruteForceGmm brute(gmm.components);
    LodOptions opt;
    opt.pixel_solid_angle = cam.pixel_solid_angle();
    LodTree lod(tree, opt);
    double peak = 0;
    for (const auto &s : camera_segments(cam, glm::dvec3(0.0), std::numeric_limits<double>::infinity())) {
        glm::dvec3 e1 = glm::normalize(glm::cross(s.d, glm::dvec3(0, 1, 0))), e2 = glm::cross(s.d, e1);
        dmat3 sm = g.cov.mat();
        double s11 = glm::dot(e1, sm * e1), s12 = glm::dot(e1, sm * e2), s22 = glm::dot(e2, sm * e2);
        double det = s11 * s22 - s12 * s12;
        glm::dvec3 off = s.o - g.mean;
        double r1 = glm::dot(off, e1), r2 = glm::dot(off, e2);
        double m2 = (s22 * r1 * r1 - 2 * s12 * r1 * r2 + s11 * r2 * r2) / det;
        glm::dvec3 want = g.power * (std::exp(-0.5 * m2) / (2 * M_PI * std::sqrt(det)) / (4 * M_PI));
        EstimatorStats st;
        glm::dvec3 got = brute.radiance(s, st), got_lod = lod.radiance(s, st);
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(got[c], want[c], 1e-10 * want[c]);
            // The tree's box may cut the far tail: below the default threshold only.
            EXPECT_NEAR(got_lod[c], want[c], 1e-10 * want[c] + 1e-3 * reference_radiance(gmm));
        }
        peak = std::max(peak, want.x);
    }
    EXPECT_GT(peak, 10 * 1e-3 * reference_radiance(gmm));
}

TEST(Lod, EmptyModelsGiveNoRadiance) {
    GmmTree empty;
    LodTree lod(empty, LodOptions());
    BruteForceGmm brute({});
    MediumSegment s;
    s.length = 10;
    s.sigma_t = glm::dvec3(0.1);
    EstimatorStats st;
    EXPECT_EQ(lod.radiance(s, st), glm::dvec3(0.0));
    EXPECT_EQ(brute.radiance(s, st), glm::dvec3(0.0));
}

// The solid-angle criterion measures the node from the camera, not from the segment's start:
// a segment after a mirror bounce starts `distance` along the eye path, where the same node
// looks smaller. Far enough, the root alone stands for the whole tree. (Issue 19, bug 4:
// `s.distance + tn` written as `tn`; and a second check of the solid-angle criterion, which
// kappa = 0 switches off.)
TEST(Lod, SolidAngleCriterionMeasuresTheEyePathFromTheCamera) {
    Gmm gmm = clustered_gmm(2000, 5);
    GmmTree tree = build_hierarchy(gmm, HierarchyOptions());
    LodOptions opt, off, by_default;
    opt.tau_t = off.tau_t = by_default.tau_t = 0;
    opt.pixel_solid_angle = off.pixel_solid_angle = by_default.pixel_solid_angle = 1e-5;
    opt.kappa = 0.25;  // criterion 2 on (it is off by default)
    off.kappa = 0;
    LodTree lod(tree, opt), no_solid(tree, off);
    BruteForceGmm brute(gmm.components);
    MediumSegment s;
    s.o = glm::dvec3(-3, 0.0, -0.15);  // along filament 1
    s.d = glm::dvec3(1, 0, 0);
    s.length = 10;
    s.sigma_t = glm::dvec3(0.1);
    uint64_t last = ~uint64_t(0), at_zero = 0;
    for (double dist : {0.0, 3.0, 30.0, 300.0, 3e4}) {
        SCOPED_TRACE(testing::Message() << "distance " << dist);
        s.distance = dist;
        EstimatorStats a, b;
        lod.radiance(s, a);
        no_solid.radiance(s, b);
        EXPECT_LE(a.integrals, last);  // farther: never finer
        last = a.integrals;
        if (dist == 0) at_zero = a.integrals;
        EXPECT_GT(b.integrals, 40u);  // boxes alone keep descending (measured 59)
        if (dist == 300.0) {
            EXPECT_LT(a.integrals * 4, at_zero);
        }
    }
    EXPECT_GT(at_zero, 40u);  // measured 59; 5 at 300 m, 1 at 30 km
    // 3e4 away the root (a few tenths across) is far below a pixel: one integral, one node.
    s.distance = 3e4;
    EstimatorStats a, c;
    glm::dvec3 l = lod.radiance(s, a), lb = brute.radiance(s, c);
    EXPECT_EQ(a.integrals, 1u);
    EXPECT_EQ(a.nodes, 1u);
    EXPECT_GT(luminance(l), 0.0);
    EXPECT_GT(luminance(lb), 0.0);
    // By default no node is taken for its size, however far: the same integrals as without.
    EstimatorStats d, o;
    EXPECT_EQ(LodTree(tree, by_default).radiance(s, d), no_solid.radiance(s, o));
    EXPECT_EQ(d.integrals, o.integrals);
    EXPECT_GT(d.integrals, 40u);
}

// Criterion 3 replaces a subtree only behind the threshold: a node whose box the ray enters
// while the throughput is still above tau_t is refined as without the criterion, so a
// segment whose whole tree lies in front of t_tau = ln(throughput / tau_t) / sigma renders
// exactly as with tau_t = 0. (The criterion at half the distance, or with sigma_max for
// sigma_min, passes the accuracy bound of AttenuationCriterionStops... but not this.)
TEST(Lod, AttenuationCriterionKeepsEveryNodeInFrontOfTheThreshold) {
    Gmm gmm = clustered_gmm(2000, 4);
    GmmTree tree = build_hierarchy(gmm, HierarchyOptions());
    LodOptions thin, thick;
    thin.kappa = thick.kappa = 0;
    thin.tau_t = 0;
    thick.tau_t = 0.05;
    LodTree a(tree, thin), b(tree, thick);
    MediumSegment s;
    s.o = glm::dvec3(-1.6, 0.0, -0.15);  // along filament 1, whose boxes end before x = 1.2
    s.d = glm::dvec3(1, 0, 0);
    s.length = 10;
    // Grey sigma 1 and a chromatic one with sigma_min 1: t_tau = ln 20 = 3.0 beyond every box.
    for (glm::dvec3 sigma : {glm::dvec3(1.0), glm::dvec3(1.0, 2.5, 4.0)}) {
        s.sigma_t = sigma;
        EstimatorStats sa, sb;
        glm::dvec3 la = a.radiance(s, sa), lb = b.radiance(s, sb);
        EXPECT_GT(sa.integrals, 20u);
        EXPECT_EQ(sb.integrals, sa.integrals) << "sigma " << sigma.x << "," << sigma.z;
        EXPECT_EQ(lb, la);
    }
    // The same segment entered at throughput 0.2 (t_tau = ln 4 = 1.39): now it cuts.
    s.sigma_t = glm::dvec3(1.0);
    s.throughput = 0.2;
    EstimatorStats sa, sb;
    a.radiance(s, sa);
    b.radiance(s, sb);
    EXPECT_LT(sb.integrals, sa.integrals);
}

TEST(Lod, LobesWeightEachGaussianByItsPhaseTowardTheEye) {
    // One Gaussian whose photons travel along +x (a scattered lobe and a direct delta); an eye
    // ray along -x (so light leaves toward it along +x: forward scattering) and one along +x.
    Gaussian g;
    g.mean = {0, 0, 0};
    g.cov = Sym3::identity(0.01);
    g.power = {1, 1, 1};
    g.weight = 1;
    g.lobe = {glm::dvec3(1, 0, 0), 5, 0.7};
    g.direct_lobe = {glm::dvec3(1, 0, 0), 1e5, 1};
    g.direct = 0.3;
    Gmm gmm;
    gmm.components = {g};
    GmmTree tree = build_hierarchy(gmm, HierarchyOptions());
    const double hg = 0.6;
    for (double dir : {-1.0, 1.0}) {
        MediumSegment s;
        s.d = {dir, 0, 0};
        s.o = -2.0 * s.d;
        s.length = 4;
        s.sigma_t = glm::dvec3(0.1);
        EstimatorStats st;
        const glm::dvec3 iso = BruteForceGmm({g}).radiance(s, st);
        s.g = hg;
        const glm::dvec3 l = BruteForceGmm({g}).radiance(s, st);
        const glm::dvec3 out(-dir, 0, 0);  // direction of travel toward the eye
        const double f = 0.3 * hg_lobe_phase(hg, prepare_hg_lobe(g.direct_lobe), out) +
                         0.7 * hg_lobe_phase(hg, prepare_hg_lobe(g.lobe), out);
        EXPECT_NEAR(l.x, iso.x * f / kIsotropicPhase, 1e-9 * l.x) << dir;
        EXPECT_NEAR(LodTree(tree, LodOptions()).radiance(s, st).x, l.x, 1e-9 * l.x) << dir;
        // Forward scattering is brighter than isotropic, backward darker.
        EXPECT_TRUE(dir < 0 ? l.x > 3 * iso.x : l.x < 0.5 * iso.x) << dir;
    }
}

TEST(Lod, OnceScatteredPhotonsRenderTheirExactPhase) {
    // A collimated beam along mu scattered once by hg(g1): the photons' directions are
    // hg(g1)-distributed about mu, and what they scatter on toward v is exactly
    // hg(g1 g2, mu . v) (hg convolved with hg). The renderer reads the lobe fitted to their
    // sums as the HG lobe of its moments, which gets this right; the vMF of the same moments
    // (the lobe's literal reading) is 16-23 % low in the forward peak and 22 % high behind
    // (measured: the HG reading within 0.2 % at every c).
    const double g1 = 0.7, g2 = 0.8;
    const glm::dvec3 mu = glm::normalize(glm::dvec3(1, 2, -2));
    Medium beam;
    beam.g = g1;
    Rng rng(11, 0);
    double W = 0;
    glm::dvec3 D(0.0);
    Sym3 DD;
    for (int i = 0; i < 400000; ++i) {
        const glm::dvec3 d = beam.sample_phase(mu, rng);
        W += 1;
        D += d;
        DD += Sym3::outer(d);
    }
    Gaussian g;
    g.cov = Sym3::identity(0.01);
    g.power = {1, 1, 1};
    g.weight = 1;
    Lobe direct_lobe;
    lobes_from_sums(W, D, DD, 0, glm::dvec3(0.0), Sym3(), g.lobe, direct_lobe, g.direct);
    for (double c : {1.0, 0.98, 0.9, 0.5, 0.0, -1.0}) {
        // An eye ray through the mean toward which light leaves at cosine c to mu.
        const glm::dvec3 out = Frame(mu).to_world({std::sqrt(1 - c * c), 0.0, c});
        MediumSegment s;
        s.d = -out;
        s.o = -2.0 * s.d;
        s.length = 4;
        s.sigma_t = glm::dvec3(0.1);
        EstimatorStats st;
        const glm::dvec3 iso = BruteForceGmm({g}).radiance(s, st);
        s.g = g2;
        const double f = BruteForceGmm({g}).radiance(s, st).x / iso.x * kIsotropicPhase;
        const double exact = hg_phase(g1 * g2, c);
        EXPECT_NEAR(f, exact, 0.01 * exact) << c;
        const double vmf = test::vmf_lobe_phase(g2, g.lobe, c);
        if (c == 1 || c == 0.98 || c == -1) {
            EXPECT_GT(std::fabs(vmf / exact - 1), 0.12) << c;
        }
    }
}
