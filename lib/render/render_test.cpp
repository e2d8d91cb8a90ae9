#include "render/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <tbb/global_control.h>

#include "render/bre.h"
#include "render/lod.h"
#include "tree/hierarchy.h"
#include "scene/materials.h"
#include "util/test_draws.h"

using namespace vp;

namespace {
Scene parse(const std::string &text) { return parse_scene(text, "t.json", ""); }

// The 2D marginal of N(mean, cov) on the plane normal to d at the crossing point of the
// line o + t d: the integral of N along the whole line.
double line_marginal(const Gaussian &g, const glm::dvec3 &o, const glm::dvec3 &d) {
    glm::dvec3 e1 =
        glm::normalize(glm::cross(d, std::fabs(d.y) < 0.9 ? glm::dvec3(0, 1, 0) : glm::dvec3(1, 0, 0)));
    glm::dvec3 e2 = glm::cross(d, e1);
    dmat3 sm = g.cov.mat();
    double s11 = glm::dot(e1, sm * e1), s12 = glm::dot(e1, sm * e2), s22 = glm::dot(e2, sm * e2);
    double det = s11 * s22 - s12 * s12;
    glm::dvec3 off = o - g.mean;
    double r1 = glm::dot(off, e1), r2 = glm::dot(off, e2);
    double m2 = (s22 * r1 * r1 - 2 * s12 * r1 * r2 + s11 * r2 * r2) / det;
    return std::exp(-0.5 * m2) / (2 * M_PI * std::sqrt(det));
}

Gaussian test_gaussian() {
    Gaussian g;
    g.mean = glm::dvec3(0.3, -0.2, 0);
    g.cov = Sym3{0.04, 0.01, 0.0, 0.02, -0.005, 0.09};
    g.power = glm::dvec3(1.0, 0.5, 0.25);
    g.weight = 1;
    return g;
}
}  // namespace

TEST(Render, SingleGaussianRendersToItsAnalyticImage) {
    // Space filled with an all but transparent medium (transmittance > 1 - 1e-7 over the
    // scene); no surfaces. The image is f c times the line integral of N per pixel centre.
    Scene scene =
        parse(R"({"camera": {"position": [0, 0, 30], "look_at": [0, 0, 0], "fov": 4, "resolution": [24, 18]},
        "media": {"air": {"sigma_s": 1e-9, "sigma_a": 0}}, "default_medium": "air",
        "lights": [{"type": "point", "position": [0, 50, 0], "power": 1}]})");
    Accel accel(scene);
    Gaussian g = test_gaussian();
    Gmm gmm;
    gmm.components = {g};
    BruteForceGmm brute(gmm.components);
    LodOptions lo;
    lo.pixel_solid_angle = scene.camera->pixel_solid_angle();
    GmmTree tree = build_hierarchy(gmm, HierarchyOptions());
    LodTree lod(tree, lo);
    for (const VolumeEstimator *est : {(const VolumeEstimator *)&brute, (const VolumeEstimator *)&lod}) {
        Renderer r(scene, accel, est, nullptr, RenderOptions());
        RenderResult res = r.render();
        ASSERT_EQ(res.image.width, 24);
        double peak = 0;
        for (int y = 0; y < 18; ++y)
            for (int x = 0; x < 24; ++x) {
                Ray ray = scene.camera->ray(x + 0.5, y + 0.5);
                double want = line_marginal(g, ray.o, ray.d) / (4 * M_PI);
                const float *px = res.image.at(x, y);
                // float pixels; the tree's box may drop < 1e-3 of the reference radiance.
                double tol = 2e-6 * want + (est == &lod ? 1e-3 * reference_radiance(gmm) : 0.0);
                for (int c = 0; c < 3; ++c) EXPECT_NEAR(px[c], want * g.power[c], tol * g.power[c] + 1e-30);
                peak = std::max(peak, want);
            }
        EXPECT_GT(peak, 0.1);  // the Gaussian is in view
    }
}

TEST(Render, MirrorShowsTheReflectedGaussian) {
    // A mirror plane z = 0 facing +z; the camera at z = 30 looks at it past a Gaussian at
    // z = 10. Each pixel sees the Gaussian twice: directly, and along the reflected ray.
    Scene scene =
        parse(R"({"camera": {"position": [0, 0, 30], "look_at": [0, 0, 0], "fov": 4, "resolution": [16, 12]},
        "media": {"air": {"sigma_s": 1e-9, "sigma_a": 0}}, "default_medium": "air",
        "materials": {"m": {"type": "mirror", "tint": [0.5, 0.5, 0.5]}},
        "shapes": [{"type": "rectangle", "center": [0, 0, 0], "edge_u": [20, 0, 0], "edge_v": [0, 20, 0], "material": "m"}],
        "lights": [{"type": "point", "position": [0, 50, 0], "power": 1}]})");
    Accel accel(scene);
    Gaussian g = test_gaussian();
    g.mean = glm::dvec3(0.5, 0.1, 10);
    BruteForceGmm brute({g});
    Renderer r(scene, accel, &brute, nullptr, RenderOptions());
    RenderResult res = r.render();
    for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 16; ++x) {
            Ray ray = scene.camera->ray(x + 0.5, y + 0.5);
            double t = -ray.o.z / ray.d.z;
            glm::dvec3 p = ray.o + t * ray.d, dr = reflect(ray.d, glm::dvec3(0, 0, 1));
            // The direct segment covers the Gaussian fully; so does the reflected one.
            double want = (line_marginal(g, ray.o, ray.d) + 0.5 * line_marginal(g, p, dr)) / (4 * M_PI);
            EXPECT_NEAR(res.image.at(x, y)[0], want, 2e-6 * want + 1e-30);
        }
}

// Behind a mirror the pixel footprint is not the path length times the pixel's angle (a
// curved mirror or a glass ball focuses it), so the level of detail takes no node for its
// size there: with a solid-angle threshold that takes the root of any tree seen directly, a
// cluster seen only in the mirror renders exactly as with the criterion off; seen directly,
// it does not.
TEST(Render, LevelOfDetailTakesNoNodeForItsSizeAfterASpecularBounce) {
    const auto render = [](double cluster_z, double kappa) {
        Scene scene = parse(
            R"({"camera": {"position": [0, 0, 30], "look_at": [0, 0, 0], "fov": 4, "resolution": [16, 12]},
            "media": {"air": {"sigma_s": 1e-9, "sigma_a": 0}}, "default_medium": "air",
            "materials": {"m": {"type": "mirror", "tint": [1, 1, 1]}},
            "shapes": [{"type": "rectangle", "center": [0, 0, 0], "edge_u": [20, 0, 0], "edge_v": [0, 20, 0], "material": "m"}],
            "lights": [{"type": "point", "position": [0, 50, 0], "power": 1}]})");
        Accel accel(scene);
        Gmm gmm;
        for (int i = 0; i < 8; ++i) {
            Gaussian g = test_gaussian();
            g.mean = glm::dvec3(i & 1 ? 0.3 : -0.3, i & 2 ? 0.3 : -0.3, cluster_z + (i & 4 ? 0.3 : -0.3));
            g.cov = Sym3::identity(0.01);
            gmm.components.push_back(g);
        }
        LodOptions lo;
        lo.kappa = kappa;
        lo.tau_t = 0;
        lo.pixel_solid_angle = scene.camera->pixel_solid_angle();
        LodTree lod(build_hierarchy(gmm, HierarchyOptions()), lo);
        Renderer r(scene, accel, &lod, nullptr, RenderOptions());
        return r.render().image;
    };
    const auto differ = [](const Image &a, const Image &b) {
        size_t n = 0;
        for (int y = 0; y < a.height; ++y)
            for (int x = 0; x < a.width; ++x) n += a.at(x, y)[0] != b.at(x, y)[0];
        return n;
    };
    const Image mirrored = render(40, 1e12), mirrored_exact = render(40, 0);  // behind the camera
    double sum = 0;
    for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 16; ++x) sum += mirrored_exact.at(x, y)[0];
    EXPECT_GT(sum, 0.0);  // the cluster is in view, in the mirror
    EXPECT_EQ(differ(mirrored, mirrored_exact), 0u);
    EXPECT_GT(differ(render(10, 1e12), render(10, 0)), 20u);  // seen directly, the criterion acts
}

TEST(Render, DirectLightThroughFogOnADiffuseFloor) {
    // A point light above a diffuse floor inside homogeneous fog, no volume estimator: the
    // pixel is albedo/pi I cos / d^2 exp(-sigma_t d).
    Scene scene =
        parse(R"({"camera": {"position": [0, 1, 3], "look_at": [0, 0, 0], "fov": 30, "resolution": [9, 7]},
        "media": {"fog": {"sigma_s": [0.2, 0.3, 0.4], "sigma_a": 0.1}}, "default_medium": "fog",
        "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.6, 0.7]}},
        "shapes": [{"type": "rectangle", "edge_u": [40, 0, 0], "edge_v": [0, 0, -40], "material": "floor"}],
        "lights": [{"type": "point", "position": [0.3, 2, -0.2], "power": [10, 20, 30]}]})");
    Accel accel(scene);
    Renderer r(scene, accel, nullptr, nullptr, RenderOptions());
    RenderResult res = r.render();
    const Medium &fog = scene.media[0];
    for (int y = 0; y < 7; ++y)
        for (int x = 0; x < 9; ++x) {
            Ray ray = scene.camera->ray(x + 0.5, y + 0.5);
            double t = -ray.o.y / ray.d.y;
            glm::dvec3 p = ray.o + t * ray.d, l = glm::dvec3(0.3, 2, -0.2) - p;
            double d = glm::length(l), cos = l.y / d;
            glm::dvec3 want = glm::dvec3(0.5, 0.6, 0.7) / M_PI * glm::dvec3(10, 20, 30) / (4 * M_PI) * cos /
                              (d * d) * fog.transmittance(d) * fog.transmittance(t);
            // 1e-4: the shadow ray starts a surface offset (2e-5 scene scale) off the floor.
            for (int c = 0; c < 3; ++c) EXPECT_NEAR(res.image.at(x, y)[c], want[c], 1e-4 * want[c]);
        }
}

TEST(Render, GlassSheetTransmitsFresnelSeries) {
    // A thin glass box between the camera and a lit wall, normal incidence: the split
    // specular paths sum the internal reflections, T = (1 - F)/(1 + F).
    Scene scene =
        parse(R"({"camera": {"position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 2, "resolution": [3, 3]},
        "materials": {"glass": {"type": "dielectric", "ior": 1.5}, "wall": {"type": "diffuse", "albedo": 0.8}},
        "shapes": [{"type": "box", "min": [-5, -5, 2], "max": [5, 5, 2.1], "material": "glass"},
                   {"type": "rectangle", "edge_u": [20, 0, 0], "edge_v": [0, 20, 0], "material": "wall"}],
        "lights": [{"type": "point", "position": [0, 0, 1], "power": 100}]})");
    Accel accel(scene);
    RenderOptions opt;
    opt.max_depth = 12;
    opt.min_throughput = 1e-9;
    Renderer with_glass(scene, accel, nullptr, nullptr, opt);
    double f = fresnel_dielectric(1.0, 1 / 1.5);
    ASSERT_NEAR(f, 0.04, 1e-12);
    double lit = 0.8 / M_PI * 100 / (4 * M_PI);  // the wall's centre, 1 m below the light
    RenderResult res = with_glass.render();
    EXPECT_NEAR(res.image.at(1, 1)[0], lit * (1 - f) / (1 + f), 1e-4 * lit);
}

TEST(Render, CropsAddUpToTheWholeImageWhateverTheThreads) {
    Scene scene = parse(
        R"({"camera": {"position": [0, 1, 4], "look_at": [0, 0.5, 0], "fov": 40, "resolution": [40, 30]},
        "media": {"fog": {"sigma_s": 0.3, "sigma_a": 0.05}}, "default_medium": "fog",
        "materials": {"floor": {"type": "diffuse", "albedo": 0.5}, "glass": {"type": "dielectric", "ior": 1.33}},
        "shapes": [{"type": "rectangle", "edge_u": [40, 0, 0], "edge_v": [0, 0, -40], "material": "floor"},
                   {"type": "sphere", "center": [0.3, 0.5, 0], "radius": 0.4, "material": "glass"}],
        "lights": [{"type": "rectangle", "center": [0, 2, 0], "edge_u": [0.5, 0, 0], "edge_v": [0, 0, 0.5], "power": 50}]})");
    // edge_u x edge_v = x cross z = -y: the light faces down.
    Accel accel(scene);
    Gaussian g = test_gaussian();
    g.mean = glm::dvec3(-0.4, 0.6, 0.2);
    BruteForceGmm brute({g});
    RenderOptions opt;
    opt.spp = 4;
    Image whole = Renderer(scene, accel, &brute, nullptr, opt).render().image;
    Image sum(40, 30);
    int crops[2][4] = {{0, 0, 17, 30}, {17, 0, 40, 30}};
    for (auto &c : crops) {
        RenderOptions o = opt;
        o.x0 = c[0], o.y0 = c[1], o.x1 = c[2], o.y1 = c[3];
        tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        Image part = Renderer(scene, accel, &brute, nullptr, o).render().image;
        for (size_t i = 0; i < sum.rgb.size(); ++i) sum.rgb[i] += part.rgb[i];
    }
    double lit = 0;
    for (size_t i = 0; i < whole.rgb.size(); ++i) {
        EXPECT_EQ(sum.rgb[i], whole.rgb[i]) << i;  // bit-identical: per-pixel random streams
        lit = std::max(lit, double(whole.rgb[i]));
    }
    EXPECT_GT(lit, 0);
    RenderOptions bad = opt;
    bad.x0 = 10, bad.x1 = 50, bad.y1 = 5;
    EXPECT_THROW(Renderer(scene, accel, &brute, nullptr, bad), Error);
}

TEST(Render, GmmAndBreOfTheSamePhotonsAgreeOnASmoothScene) {
    // Photons drawn from a smooth blob inside fog; the GMM is their maximum-likelihood fit
    // with one component (sample mean and covariance). A floor and a glass ball are in view
    // too, identical in both renders. The renders must agree within 4% relative RMS over the
    // pixels where the volume term is significant (BRE noise plus its kernel blur).
    Scene scene = parse(
        R"({"camera": {"position": [0, 0.8, 4], "look_at": [0, 0.6, 0], "fov": 35, "resolution": [48, 36]},
        "media": {"fog": {"sigma_s": 0.2, "sigma_a": 0.05}}, "default_medium": {"medium": "fog", "region": {"min": [-3, -0.01, -3], "max": [3, 3, 3]}},
        "materials": {"floor": {"type": "diffuse", "albedo": 0.5}, "glass": {"type": "dielectric", "ior": 1.5}},
        "shapes": [{"type": "rectangle", "edge_u": [40, 0, 0], "edge_v": [0, 0, -40], "material": "floor"},
                   {"type": "sphere", "center": [0.9, 0.35, 0.5], "radius": 0.35, "material": "glass"}],
        "lights": [{"type": "spot", "position": [0, 2.5, 0], "look_at": [0, 0, 0], "cone_angle": 30, "power": 20}]})");
    Accel accel(scene);
    Gaussian truth = test_gaussian();
    truth.mean = glm::dvec3(-0.2, 0.8, 0);
    truth.cov = Sym3{0.12, 0.03, 0.01, 0.08, 0.0, 0.1};
    std::mt19937_64 rng(31);
    std::normal_distribution<double> nd(0, 1);
    Cholesky ch(truth.cov);
    PhotonSet set;
    const size_t n = 300000;
    set.paths = n;
    glm::dvec3 sum(0.0);
    std::vector<glm::dvec3> xs;
    for (size_t i = 0; i < n; ++i) {
        glm::dvec3 z = draw_vec3([&] { return nd(rng); });
        glm::dvec3 x = truth.mean + glm::dvec3(ch.l00 * z.x, ch.l10 * z.x + ch.l11 * z.y,
                                               ch.l20 * z.x + ch.l21 * z.y + ch.l22 * z.z);
        Photon p;
        p.pos = glm::vec3(x);
        p.power = glm::vec3(truth.power);
        set.photons.push_back(p);
        xs.push_back(glm::dvec3(p.pos));
        sum += glm::dvec3(p.pos);
    }
    Gaussian fit;
    fit.mean = sum / double(n);
    for (const auto &x : xs) fit.cov += Sym3::outer(x - fit.mean);
    fit.cov = fit.cov * (1.0 / double(n));
    fit.power = truth.power;  // n photons of power c over n paths
    fit.weight = 1;
    BruteForceGmm gmm({fit});
    BeamRadianceEstimate bre(set, BreOptions());
    RenderOptions opt;
    Renderer rg(scene, accel, &gmm, nullptr, opt), rb(scene, accel, &bre, nullptr, opt);
    Renderer rs(scene, accel, nullptr, nullptr, opt);  // surfaces only
    Image a = rg.render().image, b = rb.render().image, s = rs.render().image;
    double se = 0, ref = 0, vmax = 0;
    for (size_t i = 0; i < a.rgb.size(); ++i) vmax = std::max(vmax, double(a.rgb[i] - s.rgb[i]));
    size_t used = 0;
    for (size_t i = 0; i < a.rgb.size(); ++i) {
        double va = a.rgb[i] - s.rgb[i];  // the volume term
        if (va < 0.05 * vmax) continue;
        se += std::pow(double(a.rgb[i]) - double(b.rgb[i]), 2);
        ref += va * va;
        ++used;
    }
    EXPECT_GT(used, a.rgb.size() / 10);
    EXPECT_LT(std::sqrt(se / ref), 0.04);  // measured 0.028
}

namespace {
// The diffuse floor y = 0 seen through homogeneous fog (or clear air), lit by one area light.
std::string area_light_scene(const std::string &light, bool fog, const std::string &more_shapes = "") {
    std::string media =
        fog ? R"("media": {"fog": {"sigma_s": [0.1, 0.15, 0.2], "sigma_a": 0.05}}, "default_medium": "fog",)"
            : "";
    return R"({"camera": {"position": [0, 2.5, 1.5], "look_at": [0, 0, 0], "fov": 20, "resolution": [27, 21]},)" +
           media +
           R"("materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.6, 0.7]}, "block": {"type": "diffuse", "albedo": 0.5}},
        "shapes": [{"type": "rectangle", "edge_u": [40, 0, 0], "edge_v": [0, 0, -40], "material": "floor"})" +
           more_shapes + R"(],
        "lights": [)" +
           light + "]}";
}
const char *kRectLight =
    R"({"type": "rectangle", "center": [0.2, 2, -0.1], "edge_u": [0.02, 0, 0], "edge_v": [0, 0, 0.02], "power": [10, 20, 30]})";
const char *kSphereLight =
    R"({"type": "sphere", "center": [0.2, 2, -0.1], "radius": 0.01, "power": [10, 20, 30]})";
}  // namespace

// Area lights' shadow rays cross the fog too: per pixel, fog over clear air is the
// transmittance along the eye ray times that along the shadow ray (a light 2 cm across: the
// latter is one value to < 1e-3). The same random streams in both renders, so the light
// samples match. (Issue 19, bug 6, and a second check of the medium factor of transmittance().)
TEST(Render, AreaLightsThroughFogAreAttenuatedAlongTheShadowRay) {
    for (const char *light : {kRectLight, kSphereLight}) {
        SCOPED_TRACE(light);
        Scene fog = parse(area_light_scene(light, true)), clear = parse(area_light_scene(light, false));
        Accel af(fog), ac(clear);
        RenderOptions opt;
        opt.spp = 1;
        Image a = Renderer(fog, af, nullptr, nullptr, opt).render().image;
        Image b = Renderer(clear, ac, nullptr, nullptr, opt).render().image;
        const Medium &m = fog.media[0];
        size_t checked = 0;
        for (int y = 0; y < 21; ++y)
            for (int x = 0; x < 27; ++x) {
                if (!(b.at(x, y)[0] > 0)) continue;
                Ray ray = fog.camera->ray(x + 0.5, y + 0.5);
                double t = -ray.o.y / ray.d.y;
                glm::dvec3 p = ray.o + t * ray.d;
                double d = glm::length(glm::dvec3(0.2, 2, -0.1) - p);
                // The pixel's sample need not be its centre: t varies by < 2 cm over a pixel.
                glm::dvec3 want = m.transmittance(t) * m.transmittance(d);
                for (int c = 0; c < 3; ++c)
                    EXPECT_NEAR(a.at(x, y)[c] / b.at(x, y)[c], want[c], 1e-2 * want[c]) << x << "," << y;
                ++checked;
            }
        EXPECT_GT(checked, 400u);
    }
}

// A floor point whose every line to the light is blocked is black, with or without fog;
// next to the blocker it is lit.
TEST(Render, AreaLightsCastShadowsBehindAnOccluder) {
    const std::string block =
        R"(, {"type": "box", "min": [-0.6, 0.9, -0.6], "max": [0.6, 1.0, 0.6], "material": "block"})";
    for (const char *light : {kRectLight, kSphereLight})
        for (bool fog : {false, true}) {
            SCOPED_TRACE(testing::Message() << light << (fog ? " fog" : " clear"));
            // Eye at floor level under the blocker's edge: it sees the floor beneath it.
            std::string text = area_light_scene(light, fog, block);
            size_t at = text.find("[0, 2.5, 1.5]");
            text.replace(at, 13, "[0, 0.4, 3]");
            Scene scene = parse(text);
            Accel acc(scene);
            RenderOptions opt;
            Image shadowed = Renderer(scene, acc, nullptr, nullptr, opt).render().image;
            // The centre pixel looks at the origin, 0.6 m inside the blocker's shadow.
            for (int c = 0; c < 3; ++c) EXPECT_EQ(shadowed.at(13, 10)[c], 0.f);
            text = area_light_scene(light, fog);
            text.replace(text.find("[0, 2.5, 1.5]"), 13, "[0, 0.4, 3]");
            Scene unblocked = parse(text);
            Accel au(unblocked);
            Image lit = Renderer(unblocked, au, nullptr, nullptr, opt).render().image;
            EXPECT_GT(lit.at(13, 10)[0], 0.f);
        }
}
