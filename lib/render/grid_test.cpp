// Grid media end to end (issue 17): a grid of constant density is the homogeneous medium for
// photon tracing, the BRE, the GMM and photon beams (same seed, round-off tolerance; beams in
// chromatic media statistically), a grid of zero density is vacuum, the renderer's
// piecewise-constant eye-ray integral stays close to fine quadrature on a varying grid, and
// beams agree with the BRE of the same paths there (issue 18).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>

#include "io/vdb_grid.h"
#include "photons/shoot.h"
#include "photons/tracer.h"
#include "render/beams.h"
#include "render/bre.h"
#include "render/lod.h"
#include "render/render.h"
#include "tree/hierarchy.h"

namespace vp {
namespace {

// n^3 voxel centres filling [-1, 1]^3 (tests/progs/make-smoke's layout), written to a file.
std::string grid_file(const std::string &name, int n, const std::function<float(const glm::dvec3 &)> &f) {
    VoxelGrid g;
    g.dims = glm::ivec3(n);
    const double h = 2.0 / n;
    g.index_to_world = glm::dmat4(h);
    g.index_to_world[3] = glm::dvec4(glm::dvec3(-1 + 0.5 * h), 1.0);
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
                g.values.push_back(f(glm::dvec3(-1 + (i + 0.5) * h, -1 + (j + 0.5) * h, -1 + (k + 0.5) * h)));
    const std::string path = testing::TempDir() + "/" + name;
    std::ofstream(path, std::ios::binary) << vdb_grid_bytes("density", g);
    return path;
}

// A box of medium (inside the grid's constant region when the medium is a grid) over a
// diffuse floor, lit by a spot light from above: photons, eye rays and shadow rays cross it.
Scene box_scene(const std::string &medium) {
    return parse_scene(
        R"({"camera": {"position": [0, 0.4, 3.5], "look_at": [0, -0.2, 0], "fov": 45, "resolution": [40, 30]},
        "media": {"fog": )" +
            medium + R"(},
        "materials": {"floor": {"type": "diffuse", "albedo": 0.5}},
        "shapes": [{"type": "box", "min": [-0.8, -0.8, -0.8], "max": [0.8, 0.8, 0.8], "interior": "fog",
                    "exterior": "vacuum", "material": {"type": "interface"}},
                   {"type": "rectangle", "center": [0, -1, 0], "edge_u": [6, 0, 0], "edge_v": [0, 0, -6], "material": "floor"}],
        "lights": [{"type": "spot", "position": [0.3, 2.5, 0.2], "look_at": [0, 0, 0], "cone_angle": 25, "power": 30}]})",
        "t.json", "");
}

std::string grid_medium(const std::string &file, const std::string &coeffs) {
    return R"({"type": "grid", "file": ")" + file + R"(", )" + coeffs + "}";
}

// The photons and the beams of the same paths.
struct Shot {
    PhotonSet photons;
    BeamSet beams;
};
Shot shoot_with_beams(const Scene &scene, uint64_t paths, uint64_t seed = 5) {
    Accel accel(scene);
    TraceOptions to;
    to.seed = seed;
    PhotonTracer tracer(scene, accel, to);
    ShootOptions so;
    so.stop = ShootStop::Paths;
    so.count = paths;
    so.progress = false;
    Shot r;
    shoot_photons(
        tracer, so,
        [&](const std::vector<Photon> &m, const std::vector<Photon> &, uint64_t n) {
            r.photons.photons.insert(r.photons.photons.end(), m.begin(), m.end());
            r.photons.paths += n;
        },
        [&](const std::vector<Beam> &b, uint64_t n) {
            r.beams.beams.insert(r.beams.beams.end(), b.begin(), b.end());
            r.beams.paths += n;
        });
    return r;
}

PhotonSet shoot(const Scene &scene, uint64_t paths) { return shoot_with_beams(scene, paths).photons; }

double relmse(const Image &a, const Image &ref) {
    double se = 0, r = 0;
    for (size_t i = 0; i < a.rgb.size(); ++i) {
        se += std::pow(double(a.rgb[i]) - double(ref.rgb[i]), 2);
        r += double(ref.rgb[i]) * double(ref.rgb[i]);
    }
    return se / r;
}

Image render(const Scene &scene, const VolumeEstimator *est) {
    Accel accel(scene);
    RenderOptions opt;
    return Renderer(scene, accel, est, nullptr, opt).render().image;
}

const char *kCoeffs = R"("sigma_s": 0.9, "sigma_a": 0.15)";

TEST(GridRender, ConstantGridTracesTheHomogeneousMediumsPhotons) {
    const std::string file = grid_file("const.vdb", 16, [](const glm::dvec3 &) { return 1.f; });
    const PhotonSet h = shoot(box_scene(std::string("{") + kCoeffs + "}"), 20000);
    const PhotonSet g = shoot(box_scene(grid_medium(file, kCoeffs)), 20000);
    ASSERT_GT(h.photons.size(), 5000u);
    ASSERT_EQ(h.photons.size(), g.photons.size());
    double dpos = 0, dpow = 0;
    size_t depth_diff = 0;
    for (size_t i = 0; i < h.photons.size(); ++i) {
        dpos = std::max(dpos, double(glm::length(h.photons[i].pos - g.photons[i].pos)));
        dpow = std::max(dpow, double(glm::length(h.photons[i].power - g.photons[i].power) /
                                     glm::length(h.photons[i].power)));
        depth_diff += h.photons[i].depth != g.photons[i].depth;
    }
    // The same random numbers; distances differ by the block crossings' round-off only.
    EXPECT_LT(dpos, 1e-5);
    EXPECT_LT(dpow, 1e-6);
    EXPECT_EQ(depth_diff, 0u);
}

// The tracer skips the ray query of a flight whose collision it reaches through majorant
// blocks no surface touches (delta_track_lazy): a surface inside the grid must still stop
// every flight that meets it. An absorbing ball in dense smoke: no photon inside it.
TEST(GridRender, NoPhotonCrossesASurfaceInsideTheGrid) {
    const std::string file = grid_file("const48.vdb", 48, [](const glm::dvec3 &) { return 1.f; });
    const Scene scene =
        parse_scene(R"({"media": {"fog": )" + grid_medium(file, R"("sigma_s": 8, "sigma_a": 0.5)") + R"(},
        "materials": {"black": {"type": "absorber"}},
        "shapes": [{"type": "box", "min": [-0.9, -0.9, -0.9], "max": [0.9, 0.9, 0.9], "interior": "fog",
                    "exterior": "vacuum", "material": {"type": "interface"}},
                   {"type": "sphere", "center": [0.05, -0.1, 0.02], "radius": 0.35, "material": "black"}],
        "lights": [{"type": "point", "position": [0.1, 0.3, 0.05], "power": 10}]})",
                    "t.json", "");
    const PhotonSet p = shoot(scene, 20000);
    ASSERT_GT(p.photons.size(), 20000u);
    size_t inside = 0, near = 0;
    for (const Photon &ph : p.photons) {
        const double r = glm::length(glm::dvec3(ph.pos) - glm::dvec3(0.05, -0.1, 0.02));
        inside += r < 0.35 - 1e-4;
        near += r < 0.45;
    }
    EXPECT_GT(near, 2000u);
    EXPECT_EQ(inside, 0u);
}

TEST(GridRender, ConstantGridRendersAsTheHomogeneousMediumWithBreAndGmm) {
    const std::string file = grid_file("const2.vdb", 16, [](const glm::dvec3 &) { return 1.f; });
    const Scene hs = box_scene(std::string("{") + kCoeffs + "}"), gs = box_scene(grid_medium(file, kCoeffs));
    PhotonSet set = shoot(hs, 20000);
    BeamRadianceEstimate bre(set, BreOptions());
    Gaussian a, b;
    a.mean = {0.1, -0.2, 0.0};
    a.cov = Sym3{0.05, 0.01, 0.0, 0.08, 0.01, 0.04};
    a.power = {1.0, 0.8, 0.6};
    a.weight = 0.5;
    b = a;
    b.mean = {-0.3, 0.3, 0.2};
    b.cov = Sym3{0.02, 0, 0, 0.02, 0, 0.03};
    Gmm gmm;
    gmm.components = {a, b};
    BruteForceGmm brute(gmm.components);
    LodTree lod(build_hierarchy(gmm, HierarchyOptions()), LodOptions());
    for (const VolumeEstimator *est :
         std::initializer_list<const VolumeEstimator *>{&bre, &brute, &lod, nullptr}) {
        const Image ih = render(hs, est), ig = render(gs, est);
        EXPECT_LT(relmse(ig, ih), 1e-20) << (est ? est->name() : "surfaces only");
    }
}

// Beams rendered with a constant radius in their own scene (the grid's density comes from it).
Image render_beams(const Scene &scene, const BeamSet &set, double piece_radii = 8.0) {
    BeamOptions opt;
    opt.radius = 0.05;
    opt.piece_radii = piece_radii;
    opt.media = &scene.media;
    const PhotonBeams pb(set, opt);
    return render(scene, &pb);
}

glm::dvec3 channel_sums(const Image &im) {
    glm::dvec3 s(0.0);
    for (size_t i = 0; i < im.rgb.size(); ++i) s[int(i % 3)] += double(im.rgb[i]);
    return s;
}

// A grid of constant density 0.5 with twice the coefficients is the homogeneous medium: the
// same random numbers give the same beams (flagged as grid beams, coefficients at density 1),
// which render the same image once the density is looked up.
TEST(GridRender, ConstantGridBeamsRenderAsTheHomogeneousMediumsBeams) {
    const std::string file = grid_file("half.vdb", 16, [](const glm::dvec3 &) { return 0.5f; });
    const Scene hs = box_scene(std::string("{") + kCoeffs + "}");
    const Scene gs = box_scene(grid_medium(file, R"("sigma_s": 1.8, "sigma_a": 0.3)"));
    const Shot h = shoot_with_beams(hs, 5000), g = shoot_with_beams(gs, 5000);
    ASSERT_GT(h.beams.beams.size(), 2000u);
    ASSERT_EQ(h.beams.beams.size(), g.beams.beams.size());
    for (size_t i = 0; i < g.beams.beams.size(); ++i) {
        ASSERT_EQ(g.beams.beams[i].flags & kBeamGrid, kBeamGrid);
        ASSERT_EQ(h.beams.beams[i].flags & kBeamGrid, 0);
        ASSERT_NEAR(g.beams.beams[i].length, h.beams.beams[i].length, 1e-5);
    }
    const Image ih = render_beams(hs, h.beams), ig = render_beams(gs, g.beams);
    const double e = relmse(ig, ih);
    std::printf("constant grid beams vs homogeneous beams: relMSE %.3g\n", e);
    EXPECT_LT(e, 1e-8);
    EXPECT_GT(channel_sums(ih).x, 0);
    // Beams of another scene: a grid beam needs the scene's grid.
    BeamOptions opt;
    opt.media = &hs.media;
    EXPECT_THROW(PhotonBeams(g.beams, opt), Error);
}

// Chromatic: delta tracking against the max channel draws other numbers than the homogeneous
// medium's spectral MIS, so the two agree in expectation only. Without the per-channel weight
// exp(-(sigma_t - mean sigma_t) tau) the red and blue sums move by about +-15%.
TEST(GridRender, ConstantChromaticGridBeamsAgreeWithTheHomogeneousMedium) {
    const std::string file = grid_file("half2.vdb", 16, [](const glm::dvec3 &) { return 0.5f; });
    const Scene hs = box_scene(R"({"sigma_s": [0.9, 0.7, 0.45], "sigma_a": 0.15})");
    const Scene gs = box_scene(grid_medium(file, R"("sigma_s": [1.8, 1.4, 0.9], "sigma_a": 0.3)"));
    const Shot h = shoot_with_beams(hs, 40000, 7), g = shoot_with_beams(gs, 40000, 8);
    // Small pieces: the weight's optical depth is carried from piece to piece.
    const Image ih = render_beams(hs, h.beams), ig = render_beams(gs, g.beams, 2.0);
    const glm::dvec3 sh = channel_sums(ih), sg = channel_sums(ig), empty = channel_sums(render(hs, nullptr));
    const double e = relmse(ig, ih);
    for (int c = 0; c < 3; ++c) {
        const double r = (sg[c] - empty[c]) / (sh[c] - empty[c]);
        std::printf("chromatic constant grid vs homogeneous, channel %d: medium's share %.4f\n", c, r);
        EXPECT_NEAR(r, 1.0, 0.03) << "channel " << c;
    }
    std::printf("relMSE %.3g\n", e);
    EXPECT_LT(e, 5e-3);
}

TEST(GridRender, ZeroDensityGridIsVacuum) {
    const std::string file = grid_file("zero.vdb", 8, [](const glm::dvec3 &) { return 0.f; });
    const Scene gs = box_scene(grid_medium(file, kCoeffs));
    const Scene vs = box_scene(R"({"sigma_s": 0, "sigma_a": 0})");
    EXPECT_FALSE(gs.has_scattering_medium());
    EXPECT_TRUE(shoot(gs, 2000).photons.empty());
    Gaussian a;
    a.mean = {0.1, -0.2, 0.0};
    a.cov = Sym3{0.05, 0.01, 0.0, 0.08, 0.01, 0.04};
    a.power = {1.0, 0.8, 0.6};
    a.weight = 1;
    BruteForceGmm brute({a});
    EXPECT_EQ(render(gs, &brute).rgb, render(vs, &brute).rgb);
}

// One eye ray through a varying grid at 32^3 and one Gaussian: the renderer's sum of closed
// forms per piece with carried transmittance against midpoint quadrature on 20000 steps, each
// step attenuated by the exactly integrated optical depth to its midpoint. Returns the
// relative error per channel.
glm::dvec3 piecewise_error(int piece_cells, uint64_t &segments) {
    const std::string file = grid_file("wavy.vdb", 32, [](const glm::dvec3 &p) {
        return float(1.5 + std::sin(4 * p.x + 1) * std::cos(3 * p.y) + 0.5 * std::sin(5 * p.z));
    });
    const Scene scene =
        box_scene(grid_medium(file, R"("sigma_s": 1.2, "sigma_a": [0.1, 0.3, 0.6], "piece_cells": )" +
                                        std::to_string(piece_cells)));
    const Medium &m = scene.media[0];
    Gaussian a;
    a.mean = {0.05, -0.1, 0.1};
    a.cov = Sym3{0.06, 0.01, 0.0, 0.05, 0.01, 0.08};
    a.power = {1.0, 1.0, 1.0};
    a.weight = 1;
    BruteForceGmm brute({a});
    Accel accel(scene);
    RenderOptions opt;
    Renderer r(scene, accel, &brute, nullptr, opt);
    // Through the box from its -x face to its +x face (x = -+0.8); the camera is in vacuum,
    // as is start, and past the +x face the ray meets nothing.
    const glm::dvec3 d = glm::normalize(glm::dvec3(1, -0.1, 0.35)), start(-0.85, 0.05, -0.3);
    const glm::dvec3 o = start + ((-0.8 - start.x) / d.x) * d;
    const double len = 1.6 / d.x;
    EstimatorStats stats;
    segments = 0;
    Rng rng(1, 0);
    const glm::dvec3 got = r.radiance({start, d}, rng, stats, segments);
    const glm::dvec3 k = m.sigma_t();
    const int steps = 20000;
    const double dt = len / steps;
    glm::dvec3 want(0.0);
    for (int s = 0; s < steps; ++s) {
        const glm::dvec3 a0 = o + (s * dt) * d;
        MediumSegment seg;
        seg.o = a0;
        seg.d = d;
        seg.length = dt;
        seg.sigma_t = glm::dvec3(0.0);
        want += glm::exp(-k * m.grid->optical_depth(o, d, 0.0, (s + 0.5) * dt)) * brute.radiance(seg, stats);
    }
    return got / want - 1.0;
}

// In a varying chromatic grid, beams and the BRE of the same light paths see the same medium.
// The BRE's photon spheres lose light across the box's faces (eye rays meet no medium beyond
// them), which the beams' 1D blur of radius 0.05 hardly does: measured beams / BRE 1.052 at
// 30000 paths, 1.035 at 120000, and 1.06 in a constant grid, the same in every channel (a
// smaller BRE lookup brings it to 1.00-1.03 with more noise). So the medium's share is checked
// loosely, and the channels against each other tightly: the chromatic weights are what differ.
TEST(GridRender, BeamsAgreeWithTheBreInAVaryingChromaticGrid) {
    const std::string file = grid_file("wavy2.vdb", 32, [](const glm::dvec3 &p) {
        return float(1.6 + std::sin(4 * p.x + 1) * std::cos(3 * p.y) + 0.5 * std::sin(5 * p.z));
    });
    const Scene scene =
        box_scene(grid_medium(file, R"("sigma_s": [1.0, 0.8, 0.5], "sigma_a": [0.1, 0.2, 0.4])"));
    const Shot shot = shoot_with_beams(scene, 30000);
    const BeamRadianceEstimate bre(shot.photons, BreOptions());
    const Image ib = render_beams(scene, shot.beams, 2.0), ip = render(scene, &bre);
    const glm::dvec3 sb = channel_sums(ib), sp = channel_sums(ip),
                     empty = channel_sums(render(scene, nullptr));
    const glm::dvec3 r = (sb - empty) / (sp - empty);
    for (int c = 0; c < 3; ++c) {
        std::printf("varying chromatic grid, beams / BRE, channel %d: medium's share %.4f\n", c, r[c]);
        EXPECT_NEAR(r[c], 1.0, 0.08) << "channel " << c;
        EXPECT_NEAR(r[c] / r.y, 1.0, 0.01) << "channel " << c << " against green";
    }
}

// A chromatic grid of varying density in the box.
Scene wavy_scene(const char *name) {
    const std::string file = grid_file(name, 32, [](const glm::dvec3 &p) {
        return float(1.6 + std::sin(4 * p.x + 1) * std::cos(3 * p.y) + 0.5 * std::sin(5 * p.z));
    });
    return box_scene(grid_medium(file, R"("sigma_s": [1.0, 0.8, 0.5], "sigma_a": [0.1, 0.2, 0.4])"));
}

// A random eye ray across the box and its run of pieces in medium m, as gmm-render hands them
// to an estimator.
MediumSegment wavy_ray(const Medium &m, Rng &rng, std::vector<MediumPiece> &pieces) {
    double u1, u2;
    rng.uniform2(u1, u2);
    MediumSegment ray;
    ray.o = glm::dvec3(-0.8, 1.2 * u1 - 0.7, 1.2 * u2 - 0.6);
    ray.d = glm::normalize(glm::dvec3(1, 0.2 - 0.4 * u2, 0.3 * u1 - 0.15));
    ray.g = m.g;
    pieces.clear();
    const glm::dvec3 k = m.sigma_t();
    m.grid->pieces(ray.o, ray.d, 0.0, 1.7, [&](double t0, double t1, double rho) {
        pieces.push_back({t0, t1, k * rho, glm::exp(-k * (rho * (t1 - t0)))});
    });
    return ray;
}

// gmm-render hands a grid medium to the estimator as a run of pieces: photon beams answer it
// with one BVH walk (PhotonBeams::add_pieces), which must equal the per-piece queries of the
// default (VolumeEstimator::add_pieces) up to rounding, on rays through a varying grid.
TEST(GridRender, BeamsAnswerARunOfPiecesAsPieceByPiece) {
    const Scene scene = wavy_scene("wavy4.vdb");
    const Medium &m = scene.media[0];
    const Shot shot = shoot_with_beams(scene, 3000);
    BeamOptions opt;
    opt.media = &scene.media;
    const PhotonBeams pb(shot.beams, opt);
    Rng rng(3, 0);
    double worst = 0, total = 0;
    uint64_t walks = 0, queries = 0;
    for (int i = 0; i < 200; ++i) {
        std::vector<MediumPiece> pieces;
        const MediumSegment ray = wavy_ray(m, rng, pieces);
        ASSERT_GT(pieces.size(), 5u);
        glm::dvec3 th1(0.7, 0.8, 0.9), th2 = th1, out1(0.0), out2(0.0);
        EstimatorStats s1, s2;
        const uint64_t n1 = pb.add_pieces(ray, pieces, th1, out1, s1);
        const uint64_t n2 = pb.VolumeEstimator::add_pieces(ray, pieces, th2, out2, s2);
        EXPECT_EQ(n1, n2);
        EXPECT_EQ(th1, th2);  // the same products, in the same order
        for (int c = 0; c < 3; ++c) {
            worst = std::max(worst, std::fabs(out1[c] - out2[c]) / std::max(1e-300, std::fabs(out2[c])));
            total += out2[c];
        }
        walks += s1.nodes;
        queries += s2.nodes;
    }
    std::printf("run of pieces vs piece by piece: worst relative difference %.3g; BVH nodes %llu vs %llu\n",
                worst, (unsigned long long)walks, (unsigned long long)queries);
    EXPECT_GT(total, 0);
    EXPECT_LT(worst, 1e-6);
    EXPECT_LT(walks * 3, queries);
}

// The LOD tree answers a run of pieces in one traversal (LodTree::add_pieces). With every leaf
// accepted (no solid-angle or throughput criterion) it is the per-piece default up to rounding;
// with them, its cut is chosen along the run rather than per piece, so it stays within the LOD
// error of brute force, and it visits far fewer nodes.
TEST(GridRender, LodAnswersARunOfPiecesAsPieceByPiece) {
    const Scene scene = wavy_scene("wavy5.vdb");
    const Medium &m = scene.media[0];
    Rng rng(11, 0);
    Gmm gmm;
    for (int i = 0; i < 600; ++i) {
        Gaussian g;
        double u1, u2;
        rng.uniform2(u1, u2);
        const double u3 = rng.uniform();
        g.mean = glm::dvec3(1.6 * u1 - 0.8, 1.6 * u2 - 0.8, 1.6 * u3 - 0.8);
        const double r = 0.01 + 0.03 * rng.uniform();
        g.cov = Sym3{r * r, 0.3 * r * r, 0.0, r * r, 0.0, 2 * r * r};
        g.power = {1.0, 0.7, 0.4};
        g.weight = 1.0 / 600;
        gmm.components.push_back(g);
    }
    const GmmTree tree = build_hierarchy(gmm, HierarchyOptions());
    LodOptions all_leaves;
    all_leaves.tau_t = 0;
    LodOptions lod_opt;  // solid angle of a pixel of a 320-wide view of the box
    lod_opt.pixel_solid_angle = std::pow(0.9 / 320, 2);
    const LodTree exact(tree, all_leaves), lod(tree, lod_opt);
    const BruteForceGmm brute(gmm.components);
    double worst_exact = 0, worst_lod = 0;
    glm::dvec3 sum_lod(0.0), sum_brute(0.0);
    uint64_t walks = 0, queries = 0;
    for (int i = 0; i < 200; ++i) {
        std::vector<MediumPiece> pieces;
        MediumSegment ray = wavy_ray(m, rng, pieces);
        ray.distance = 2.0;
        ASSERT_GT(pieces.size(), 5u);
        const glm::dvec3 th0(0.7, 0.8, 0.9);
        glm::dvec3 th[4] = {th0, th0, th0, th0},
                   out[4] = {glm::dvec3(0.0), glm::dvec3(0.0), glm::dvec3(0.0), glm::dvec3(0.0)};
        EstimatorStats st[4];
        const uint64_t n0 = exact.add_pieces(ray, pieces, th[0], out[0], st[0]);
        const uint64_t n1 = exact.VolumeEstimator::add_pieces(ray, pieces, th[1], out[1], st[1]);
        lod.add_pieces(ray, pieces, th[2], out[2], st[2]);
        brute.add_pieces(ray, pieces, th[3], out[3], st[3]);
        EXPECT_EQ(n0, n1);
        EXPECT_EQ(th[0], th[1]);
        EXPECT_EQ(th[2], th[1]);
        for (int c = 0; c < 3; ++c) {
            worst_exact =
                std::max(worst_exact, std::fabs(out[0][c] - out[1][c]) / std::max(1e-300, out[1][c]));
            worst_lod = std::max(worst_lod, std::fabs(out[2][c] - out[3][c]) / std::max(1e-300, out[3][c]));
        }
        sum_lod += out[2];
        sum_brute += out[3];
        walks += st[0].nodes;
        queries += st[1].nodes;
    }
    std::printf("LOD run of pieces: exact worst %.3g, LOD worst %.3g, sums %.4g / %.4g; nodes %llu vs %llu\n",
                worst_exact, worst_lod, sum_lod.x, sum_brute.x, (unsigned long long)walks,
                (unsigned long long)queries);
    EXPECT_GT(sum_brute.x, 0);
    EXPECT_LT(worst_exact, 1e-9);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(sum_lod[c] / sum_brute[c], 1.0, 0.02) << c;
    EXPECT_LT(worst_lod, 0.05);
    EXPECT_LT(walks * 3, queries);
}

TEST(GridRender, PiecewiseEyeRayIntegralIsCloseToFineQuadrature) {
    // Measured: -3.6e-3..-5.7e-3 with the default 2 cells a piece (21 pieces), -1.0e-3..-1.5e-3
    // with 1 (41): second order in the piece length, as piecewise-constant extinction with exact
    // piece integrals is. Dropping the carried transmittance or misplacing a piece costs
    // tens of percent.
    uint64_t n2 = 0, n1 = 0;
    const glm::dvec3 e2 = piecewise_error(2, n2), e1 = piecewise_error(1, n1);
    for (int c = 0; c < 3; ++c) {
        std::printf(
            "piecewise vs fine quadrature, channel %d: %.2e (2 cells a piece, %llu pieces), %.2e (1, %llu)\n",
            c, e2[c], (unsigned long long)n2, e1[c], (unsigned long long)n1);
        EXPECT_LT(std::fabs(e2[c]), 8e-3) << "channel " << c;
        EXPECT_LT(std::fabs(e1[c]), 0.4 * std::fabs(e2[c])) << "channel " << c;
    }
    EXPECT_GT(n1, n2);
}

}  // namespace
}  // namespace vp
