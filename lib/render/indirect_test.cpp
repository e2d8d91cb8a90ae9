// Lights as geometry and the indirect light on diffuse surfaces (issue 11): a seen light shows
// exactly its radiance times the transmittance, photons, eye rays and shadow rays stop at a
// light, and the global surface photons reproduce the irradiance a medium scatters onto a plane
// as computed here by numerical quadrature of single scattering.
#include <gtest/gtest.h>

#include <cmath>

#include "photons/shoot.h"
#include "photons/tracer.h"
#include "render/render.h"
#include "render/surface_photons.h"

using namespace vp;

namespace {
Scene parse(const std::string &text) { return parse_scene(text, "t.json", ""); }

std::vector<Photon> shoot_paths(const Scene &scene, const Accel &accel, uint64_t paths, bool surface,
                                std::vector<Photon> *surface_out = nullptr) {
    TraceOptions to;
    to.seed = 5;
    to.surface_photons = surface;
    PhotonTracer tracer(scene, accel, to);
    ShootOptions so;
    so.stop = ShootStop::Paths;
    so.count = paths;
    so.progress = false;
    std::vector<Photon> medium;
    shoot_photons(tracer, so, [&](const std::vector<Photon> &m, const std::vector<Photon> &s, uint64_t) {
        medium.insert(medium.end(), m.begin(), m.end());
        if (surface_out) surface_out->insert(surface_out->end(), s.begin(), s.end());
    });
    return medium;
}
}  // namespace

TEST(AreaLights, SeenRectangleShowsRadianceTimesTransmittanceFrontOnly) {
    // A 0.5 x 0.8 rectangle light in the plane z = 0 shining along +z (u x v = x x y), in fog
    // of sigma_t 0.3; the eye 4 units away on the emitting side.
    const std::string light = R"({"type": "rectangle", "center": [0, 0, 0], "edge_u": [0.5, 0, 0],
        "edge_v": [0, 0.8, 0], "power": [2, 3, 4]})";
    Scene front = parse(
        R"({"camera": {"position": [0.1, 0.05, 4], "look_at": [0.1, 0.05, 0], "fov": 1, "resolution": [3, 3]},
        "media": {"fog": {"sigma_s": 0.2, "sigma_a": 0.1}}, "default_medium": "fog", "lights": [)" +
        light + "]}");
    Accel fa(front);
    Renderer fr(front, fa, nullptr, nullptr, RenderOptions());
    Rng rng(1, 1);
    EstimatorStats st;
    uint64_t seg = 0;
    glm::dvec3 l = fr.radiance(front.camera->ray(1.5, 1.5), rng, st, seg);
    const glm::dvec3 expect = glm::dvec3(2, 3, 4) / (M_PI * 0.4) * std::exp(-0.3 * 4);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(l[c], expect[c], 1e-5 * expect[c]);
    // A sphere light seen from outside: the same formula with area 4 pi r^2.
    Scene sph =
        parse(R"({"camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 1, "resolution": [3, 3]},
        "media": {"fog": {"sigma_s": 0.2, "sigma_a": 0.1}}, "default_medium": "fog",
        "lights": [{"type": "sphere", "center": [0, 0, 0], "radius": 0.5, "power": 6}]})");
    Accel sa(sph);
    Renderer sr(sph, sa, nullptr, nullptr, RenderOptions());
    glm::dvec3 ls = sr.radiance(sph.camera->ray(1.5, 1.5), rng, st, seg);
    EXPECT_NEAR(ls.x, 6 / (M_PI * 4 * M_PI * 0.25) * std::exp(-0.3 * 2.5), 1e-5 * ls.x);
    // From behind, the light is black and hides the lit diffuse wall beyond it (which an eye
    // ray passing through the light would see).
    Scene back =
        parse(R"({"camera": {"position": [0, 0, -4], "look_at": [0, 0, 0], "fov": 1, "resolution": [3, 3]},
        "materials": {"white": {"type": "diffuse", "albedo": 0.8}},
        "shapes": [{"type": "rectangle", "center": [0, 0, 1], "edge_u": [4, 0, 0], "edge_v": [0, 4, 0], "material": "white"}],
        "lights": [)" +
              light + R"(, {"type": "point", "position": [0, 0, 0.5], "power": 10}]})");
    Accel ba(back);
    Renderer br(back, ba, nullptr, nullptr, RenderOptions());
    EXPECT_EQ(br.radiance(back.camera->ray(1.5, 1.5), rng, st, seg), glm::dvec3(0.0));
    // The wall beside the light is lit (the camera's ray past the light's edge).
    Ray past{{0.6, 0, -4}, {0, 0, 1}};
    EXPECT_GT(br.radiance(past, rng, st, seg).x, 0.0);
}

TEST(AreaLights, PhotonsAndShadowRaysStopAtALight) {
    // A point light inside a sphere light (whose own photons are all but never drawn) in fog:
    // no photon gets outside the sphere. Without the sphere as geometry they would spread.
    Scene scene = parse(R"({"media": {"fog": {"sigma_s": 0.5, "sigma_a": 0.05}}, "default_medium": "fog",
        "lights": [{"type": "point", "position": [0, 0, 0], "power": 1},
                   {"type": "sphere", "center": [0, 0, 0], "radius": 1, "power": 1e-15}]})");
    Accel accel(scene);
    std::vector<Photon> ph = shoot_paths(scene, accel, 20000, false);
    ASSERT_GT(ph.size(), 5000u);
    for (const Photon &p : ph) ASSERT_LT(glm::length(glm::dvec3(p.pos)), 1.0);
    // A rectangle light between a point light and a floor shadows the floor below it.
    Scene sh =
        parse(R"({"camera": {"position": [0, 5, 5], "look_at": [0, 0, 0], "fov": 40, "resolution": [4, 4]},
        "materials": {"white": {"type": "diffuse", "albedo": 0.8}},
        "shapes": [{"type": "rectangle", "center": [0, 0, 0], "edge_u": [10, 0, 0], "edge_v": [0, 0, -10], "material": "white"}],
        "lights": [{"type": "point", "position": [0, 2, 0], "power": 10},
                   {"type": "rectangle", "center": [0, 1, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, -1], "power": 1e-9}]})");
    Accel sa(sh);
    Renderer r(sh, sa, nullptr, nullptr, RenderOptions());
    Rng rng(3, 3);
    SurfaceHit under, beside;
    ASSERT_TRUE(sa.intersect({{0, 0.5, 0}, {0, -1, 0}}, under));
    ASSERT_TRUE(sa.intersect({{3, 0.5, 0}, {0, -1, 0}}, beside));
    EXPECT_LT(r.direct_irradiance(under, {0, 1, 0}, kVacuum, rng).x, 1e-8);
    const double d2 = 9 + 4, expect = 10 / (4 * M_PI) / d2 * (2 / std::sqrt(d2));
    EXPECT_NEAR(r.direct_irradiance(beside, {0, 1, 0}, kVacuum, rng).x, expect, 1e-9 * expect);
}

namespace {
// Irradiance that single scattering delivers to the point below a point light of power phi at
// height h over a plane, in an infinite medium (sigma_s, sigma_t): E = 2 pi int_0^{pi/2}
// sin a cos a L(a) da, L(a) the radiance scattered once towards the plane point from
// direction a off the normal. Along the ray t, the light is at distance d(t) with closest
// approach D = h sin a at t_c = h cos a; t = t_c + D tan(phi') turns dt / d^2 into dphi' / D,
// which, with sin a / D = 1 / h, leaves a smooth integrand on a square.
double single_scatter_irradiance(double phi, double h, double sigma_s, double sigma_t) {
    const int na = 1500, nf = 1500;
    double e = 0;
    for (int i = 0; i < na; ++i) {
        const double a = (i + 0.5) * (M_PI / 2) / na;
        const double D = h * std::sin(a), tc = h * std::cos(a);
        const double f0 = a - M_PI / 2, f1 = M_PI / 2;
        double inner = 0;
        for (int j = 0; j < nf; ++j) {
            const double f = f0 + (j + 0.5) * (f1 - f0) / nf;
            const double t = tc + D * std::tan(f), d = D / std::cos(f);
            inner += std::exp(-sigma_t * (t + d));
        }
        inner *= (f1 - f0) / nf;
        e += std::cos(a) * inner / h;  // sin a * L(a) with L's 1/D folded into 1/h
    }
    e *= (M_PI / 2) / na;
    return 2 * M_PI * sigma_s * phi / (16 * M_PI * M_PI) * e;
}
}  // namespace

TEST(GlobalSurfacePhotons, MediumScatteredIrradianceMatchesQuadrature) {
    // A point light 1 m above a black diffuse plane (so photons end where they land) in an
    // infinite medium; the plane's 40 x 40 m beyond which nothing returns (exp(-20)).
    const double sigma_s = 0.5, sigma_t = 1.0, h = 1.0;
    Scene scene = parse(R"({"media": {"fog": {"sigma_s": 0.5, "sigma_a": 0.5}}, "default_medium": "fog",
        "materials": {"black": {"type": "diffuse", "albedo": 0}},
        "shapes": [{"type": "rectangle", "center": [0, 0, 0], "edge_u": [40, 0, 0], "edge_v": [0, 0, -40], "material": "black"}],
        "lights": [{"type": "point", "position": [0, 1, 0], "power": 1}]})");
    Accel accel(scene);
    const uint64_t paths = 3000000;
    std::vector<Photon> surface;
    shoot_paths(scene, accel, paths, true, &surface);
    PhotonSet single, all;
    single.paths = all.paths = paths;
    for (const Photon &p : surface) {
        ASSERT_EQ(p.flags, kPhotonSurface);  // global photons: no specular surface here
        ASSERT_GE(p.depth, 1);               // never the direct light
        all.photons.push_back(p);
        if (p.depth == 1) single.photons.push_back(p);
    }
    const double quad = single_scatter_irradiance(1.0, h, sigma_s, sigma_t);
    // The photons in a disc of radius 0.15 (box kernel): within 4 standard errors (measured
    // from the photons' powers) plus 1% for the curvature of E over the disc.
    double disc = 0, disc2 = 0;
    size_t n = 0;
    const double r = 0.15;
    for (const Photon &p : single.photons)
        if (p.pos.x * p.pos.x + p.pos.z * p.pos.z < r * r)
            disc += p.power.x, disc2 += double(p.power.x) * p.power.x, ++n;
    const double rel_se = std::sqrt(disc2) / disc;
    disc /= double(paths) * M_PI * r * r;
    EXPECT_GT(n, 2000u);
    EXPECT_NEAR(disc, quad, (4 * rel_se + 0.01) * quad) << "photons " << n;
    // The integrator's estimate (the global map, Simpson kernel) with k = 2000 photons: noise
    // ~2.5% (1.1 / sqrt(k) for this kernel), kernel bias < 1% at its radius (~0.15 h);
    // tolerance 6%.
    SurfacePhotonOptions so;
    so.global_k = 2000;
    SurfacePhotonMap map(single, so);
    EXPECT_EQ(map.global_size(), single.photons.size());
    const double est = map.irradiance({0, 0, 0}, {0, 1, 0}).x;
    EXPECT_NEAR(est, quad, 0.06 * quad);
    // Multiple scattering only adds; from below the plane nothing arrives.
    SurfacePhotonMap every(all, so);
    EXPECT_GT(every.irradiance({0, 0, 0}, {0, 1, 0}).x, 1.05 * est);
    EXPECT_EQ(every.irradiance({0, 0, 0}, {0, -1, 0}).x, 0.0);
    std::printf("single-scattering irradiance: quadrature %.6g, photons in a disc %.6g (%zu), k-NN %.6g\n",
                quad, disc, n, est);
}

namespace {
// A sphere light of radius r = 0.3 and power 4 pi at the centre of a closed diffuse sphere of
// radius R = 1 and albedo 0.5, in vacuum. The wall gets E_d = P / (4 pi R^2) = 1 directly, and
// of the light it sends back a fraction 1 - (r/R)^2 reaches the wall again (the form factor
// of the inner sphere seen from the outer is (r/R)^2; the light's surface is black), so its
// radiosity is B = rho E_d / (1 - rho (1 - (r/R)^2)) and its radiance B / pi everywhere.
const char *kFurnace =
    R"({"camera": {"position": [0, 0.6, 0], "look_at": [1, 0.6, 0], "fov": 30, "resolution": [8, 8]},
    "materials": {"wall": {"type": "diffuse", "albedo": 0.5}},
    "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "wall"}],
    "lights": [{"type": "sphere", "center": [0, 0, 0], "radius": 0.3, "power": 12.566370614359172}]})";
const double kFurnaceRadiance = 0.5 / (1 - 0.5 * (1 - 0.09)) / M_PI;

void image_mean(const Image &im, double &mean, double &se) {
    double s = 0, s2 = 0;
    const int n = im.width * im.height;
    for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x) s += im.at(x, y)[0], s2 += double(im.at(x, y)[0]) * im.at(x, y)[0];
    mean = s / n;
    se = std::sqrt(std::max(0.0, s2 / n - mean * mean) / n);
}
}  // namespace

TEST(PathTracer, FurnaceWithSphereLightMatchesRadiosity) {
    Scene scene = parse(kFurnace);
    Accel accel(scene);
    RenderOptions ro;
    ro.path_trace = true;
    ro.spp = 256;
    ro.seed = 2;
    Renderer r(scene, accel, nullptr, nullptr, ro);
    RenderResult res = r.render();
    double mean, se;
    image_mean(res.image, mean, se);
    EXPECT_NEAR(mean, kFurnaceRadiance, 5 * se + 1e-3 * kFurnaceRadiance) << "se " << se;
    EXPECT_LT(se, 0.01 * kFurnaceRadiance);
    std::printf("furnace: radiosity %.5f, path tracer %.5f +- %.5f\n", kFurnaceRadiance, mean, se);
    // Deterministic for a seed, and crops add up to the whole.
    RenderOptions a = ro, b = ro;
    a.y1 = 3, a.x0 = 0, a.y0 = 0, a.x1 = 8;
    b.y0 = 3, b.x0 = 0, b.x1 = 8, b.y1 = 8;
    RenderResult ra = Renderer(scene, accel, nullptr, nullptr, a).render();
    RenderResult rb = Renderer(scene, accel, nullptr, nullptr, b).render();
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x)
            ASSERT_EQ(ra.image.at(x, y)[0] + rb.image.at(x, y)[0], res.image.at(x, y)[0]) << x << "," << y;
}

TEST(GlobalSurfacePhotons, FurnaceInterreflectionMatchesRadiosity) {
    // The photon side of the same furnace: direct light by next-event estimation plus the
    // global photons (all interreflection: depth >= 1) through the shared integrator.
    Scene scene = parse(kFurnace);
    Accel accel(scene);
    PhotonSet set;
    set.paths = 200000;
    shoot_paths(scene, accel, set.paths, true, &set.photons);
    SurfacePhotonOptions so;
    SurfacePhotonMap map(set, so);
    EXPECT_EQ(map.caustic_size(), 0u);
    EXPECT_GT(map.global_size(), 100000u);
    RenderOptions ro;
    ro.light_samples = 1024;  // direct light to ~0.5% over the image (65% of samples miss the light)
    Renderer r(scene, accel, nullptr, &map, ro);
    RenderResult res = r.render();
    double mean, se;
    image_mean(res.image, mean, se);
    // k = 120: ~10% noise per pixel, well averaged over 64 pixels (the estimates overlap
    // little); the curvature of the wall biases the planar kernel by ~(r_k / R)^2 ~ 1e-3.
    EXPECT_NEAR(mean, kFurnaceRadiance, 0.03 * kFurnaceRadiance) << "se " << se;
    std::printf("furnace: radiosity %.5f, direct + global photons %.5f\n", kFurnaceRadiance, mean);
    // Final gathering (64 gather rays, which land on the wall and read direct light and the
    // photon estimates there) converges to the same radiance.
    RenderOptions fo = ro;
    fo.light_samples = 64;
    fo.final_gather = 64;
    image_mean(Renderer(scene, accel, nullptr, &map, fo).render().image, mean, se);
    EXPECT_NEAR(mean, kFurnaceRadiance, 0.03 * kFurnaceRadiance);
    std::printf("furnace: radiosity %.5f, final gathering %.5f\n", kFurnaceRadiance, mean);
    // Without the global photons only the direct part remains: B_d = rho E_d / pi.
    Renderer d(scene, accel, nullptr, nullptr, ro);
    image_mean(d.render().image, mean, se);
    EXPECT_NEAR(mean, 0.5 / M_PI, 0.025 * 0.5 / M_PI);
}
