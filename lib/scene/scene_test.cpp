#include "scene/scene.h"

#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "scene/accel.h"
#include "util/error.h"
#include "util/rng.h"

namespace vp {
namespace {

const char *kScene = R"({
  "units": "m",
  "camera": {"position": [0, 1, 5], "look_at": [0, 1, 0], "fov": 40, "resolution": [64, 48]},
  "media": {"fog": {"sigma_s": 0.5, "sigma_a": [0.1, 0.2, 0.3]}},
  "default_medium": {"medium": "fog", "region": {"min": [-2, -0.5, -2], "max": [2, 3, 2]}},
  "materials": {"glass": {"type": "dielectric", "ior": 1.5},
                "floor": {"type": "diffuse", "albedo": 0.5}},
  "shapes": [
    {"type": "sphere", "name": "ball", "center": [0, 1, 0], "radius": 0.5, "material": "glass"},
    {"type": "rectangle", "edge_u": [10, 0, 0], "edge_v": [0, 0, -10], "material": "floor"}
  ],
  "lights": [
    {"type": "spot", "position": [0, 2.5, 0], "look_at": [0, 0, 0], "cone_angle": 20,
     "power": [10, 20, 30], "transform": {"translate":
        {"keyframes": [{"frame": 0, "value": [0, 0, 0]}, {"frame": 10, "value": [1, 0, 0]}]}}}
  ]
})";

Scene parse(const std::string &text, double frame = 0) { return parse_scene(text, "t.json", "", frame); }

// The message of the Error that parsing `text` throws ("" if none).
std::string parse_error(const std::string &text) {
    try {
        parse(text);
    } catch (const Error &e) {
        return e.what();
    }
    return "";
}

TEST(Scene, ParsesEverySection) {
    Scene s = parse(kScene);
    EXPECT_EQ(s.units, "m");
    ASSERT_TRUE(s.camera);
    EXPECT_EQ(s.camera->width, 64);
    EXPECT_NEAR(s.camera->forward.z, -1.0, 1e-12);
    ASSERT_EQ(s.media.size(), 1u);
    EXPECT_EQ(s.media[0].sigma_s, Rgb(0.5));
    EXPECT_EQ(s.media[0].sigma_a, Rgb(0.1, 0.2, 0.3));
    EXPECT_EQ(s.default_medium, 0);
    EXPECT_TRUE(s.default_region);
    // ball, floor, and the region box appended last.
    ASSERT_EQ(s.shapes.size(), 3u);
    const Shape &ball = s.shapes[0];
    EXPECT_TRUE(ball.is_sphere());
    EXPECT_EQ(ball.name, "ball");
    EXPECT_TRUE(ball.transition);  // a closed dielectric: vacuum inside, fog outside
    EXPECT_EQ(ball.interior, kVacuum);
    EXPECT_EQ(ball.exterior, 0);
    EXPECT_EQ(s.materials[size_t(ball.material)].type, MaterialType::Dielectric);
    const Shape &floor = s.shapes[1];
    EXPECT_EQ(floor.name, "shapes[1]");
    EXPECT_FALSE(floor.transition);
    EXPECT_EQ(floor.mesh.triangles.size(), 2u);
    // Normal of edge_u x edge_v = x cross -z = +y.
    glm::dvec3 n = glm::cross(glm::dvec3(floor.mesh.positions[1] - floor.mesh.positions[0]),
                              glm::dvec3(floor.mesh.positions[2] - floor.mesh.positions[0]));
    EXPECT_GT(n.y, 0);
    EXPECT_EQ(s.shapes[2].type, ShapeType::Region);
    EXPECT_EQ(s.materials[size_t(s.shapes[2].material)].type, MaterialType::Interface);
    ASSERT_EQ(s.lights.size(), 1u);
    EXPECT_EQ(s.lights[0].type, LightType::Spot);
    EXPECT_NEAR(s.lights[0].direction.y, -1.0, 1e-12);
    EXPECT_EQ(s.lights[0].falloff_start, 15.0);  // default: cone_angle - 5
}

TEST(Scene, KeyframesInterpolateAndHold) {
    EXPECT_NEAR(parse(kScene, -3).lights[0].position.x, 0.0, 1e-12);
    EXPECT_NEAR(parse(kScene, 2.5).lights[0].position.x, 0.25, 1e-12);
    EXPECT_NEAR(parse(kScene, 10).lights[0].position.x, 1.0, 1e-12);
    EXPECT_NEAR(parse(kScene, 50).lights[0].position.x, 1.0, 1e-12);
}

TEST(Scene, TransformRotatesAndScales) {
    Scene s = parse(
        R"({"shapes": [{"type": "sphere", "radius": 1, "center": [1, 0, 0], "material": {"type": "absorber"},
        "transform": {"rotate": {"axis": [0, 0, 1], "angle": 90}, "scale": 2, "translate": [0, 0, 5]}}],
        "lights": [{"type": "point", "position": [0, 0, 0], "power": 1}]})");
    EXPECT_NEAR(s.shapes[0].center.x, 0.0, 1e-12);
    EXPECT_NEAR(s.shapes[0].center.y, 2.0, 1e-12);
    EXPECT_NEAR(s.shapes[0].center.z, 5.0, 1e-12);
    EXPECT_NEAR(s.shapes[0].radius, 2.0, 1e-12);
}

TEST(Scene, ErrorsNameThePathAndTheProblem) {
    const std::string light = R"("lights": [{"type": "point", "position": [0, 0, 0], "power": 1}])";
    EXPECT_EQ(
        parse_error(
            R"({"shapes": [{"type": "sphere", "raduis": 1, "radius": 1, "material": {"type": "absorber"}}], )" +
            light + "}"),
        "t.json: /shapes/0: unknown key \"raduis\" for a shape (known: comment, type, name, transform, "
        "material, center, radius, interior, exterior)");
    EXPECT_EQ(parse_error(R"({"media": {"fog": {"sigma_s": [1, -0.5, 1], "sigma_a": 0}}, )" + light + "}"),
              "t.json: /media/fog/sigma_s: every channel must lie in [0, inf] (got -0.5)");
    EXPECT_EQ(
        parse_error(R"({"shapes": [{"type": "sphere", "radius": -1, "material": {"type": "absorber"}}], )" +
                    light + "}"),
        "t.json: /shapes/0/radius: must be > 0 (got -1)");
    EXPECT_EQ(
        parse_error(
            R"({"shapes": [{"type": "mesh", "file": "no/such.obj", "material": {"type": "absorber"}}], )" +
            light + "}"),
        "t.json: /shapes/0/file: no/such.obj: No such file or directory");
    EXPECT_EQ(
        parse_error(R"({"lights": [{"type": "point", "position": [0, NaN, 0], "power": 1}]})").substr(0, 21),
        "t.json: invalid JSON:");
    EXPECT_EQ(parse_error(R"({"lights": [{"type": "point", "position": [0, 1e999, 0], "power": 1}]})")
                  .substr(0, 21),
              "t.json: invalid JSON:");
    EXPECT_EQ(parse_error(R"({"units": "m", "units": "cm", )" + light + "}"),
              "t.json: invalid JSON: the key \"units\" appears twice in one object");
    EXPECT_EQ(
        parse_error(
            R"({"lights": [{"type": "spot", "position": [0, 0, 0], "direction": [0, 0, 0], "cone_angle": 10, "power": 1}]})"),
        "t.json: /lights/0/direction: must be a non-zero vector");
    EXPECT_EQ(
        parse_error(R"({"shapes": [{"type": "sphere", "radius": 1, "material": "steel"}], )" + light + "}"),
        "t.json: /shapes/0/material: unknown material \"steel\" (defined: none)");
    EXPECT_EQ(
        parse_error(
            R"({"shapes": [{"type": "rectangle", "edge_u": [1,0,0], "edge_v": [0,1,0], "interior": "vacuum", "material": {"type": "absorber"}}], )" +
            light + "}"),
        "t.json: /shapes/0: a rectangle is not closed and cannot bound a medium");
    EXPECT_EQ(parse_error("{}"), "t.json: /: the scene has no lights");
    EXPECT_EQ(
        parse_error(
            R"({"lights": [{"type": "point", "position": {"keyframes": [{"frame": 1, "value": [0,0,0]}, {"frame": 1, "value": [1,1,1]}]}, "power": 1}]})"),
        "t.json: /lights/0/position/keyframes/1/frame: keyframes must have increasing frames");
}

TEST(Scene, MediaTakeAnIsotropicOrHgPhaseFunction) {
    const std::string light = R"("lights": [{"type": "point", "position": [0, 0, 0], "power": 1}])";
    auto medium = [&](const std::string &phase) {
        return R"({"media": {"fog": {"sigma_s": 1, "sigma_a": 0)" + phase + "}}, " + light + "}";
    };
    Scene s = parse(medium(R"(, "phase": {"type": "hg", "g": -0.4})"));
    EXPECT_EQ(s.media[0].g, -0.4);
    EXPECT_TRUE(s.anisotropic());
    for (const char *iso : {"", R"(, "phase": "isotropic")", R"(, "phase": {"type": "isotropic"})",
                            R"(, "phase": {"type": "hg", "g": 0})"}) {
        Scene t = parse(medium(iso));
        EXPECT_TRUE(t.media[0].isotropic()) << iso;
        EXPECT_FALSE(t.anisotropic()) << iso;
    }
    EXPECT_EQ(parse_error(medium(R"(, "phase": {"type": "hg", "g": 1})")),
              "t.json: /media/fog/phase/g: must lie in (-1, 1) (got 1)");
    EXPECT_EQ(parse_error(medium(R"(, "phase": {"type": "hg", "g": -1})")),
              "t.json: /media/fog/phase/g: must lie in (-1, 1) (got -1)");
    EXPECT_EQ(parse_error(medium(R"(, "phase": {"type": "hg"})")),
              "t.json: /media/fog/phase: missing key \"g\" (a phase function)");
    EXPECT_EQ(
        parse_error(medium(R"(, "phase": {"type": "rayleigh"})")),
        "t.json: /media/fog/phase/type: unknown phase function type \"rayleigh\" (known: isotropic, hg)");
    EXPECT_EQ(parse_error(medium(R"(, "phase": "hg")")),
              "t.json: /media/fog/phase: unknown phase function \"hg\" (known: isotropic, or an object "
              "{\"type\": \"hg\", \"g\": g})");
    EXPECT_EQ(parse_error(medium(R"(, "phase": {"type": "isotropic", "g": 0.5})")),
              "t.json: /media/fog/phase: unknown key \"g\" for a phase function (known: comment, type)");
}

TEST(Scene, DamagedInputsFailCleanly) {
    // Random byte edits of a valid scene must give vp::Error (or a valid scene), never
    // another exception, a crash or a hang; run under ASan/UBSan by `make test SANITIZE=1`.
    Rng rng(11, 0);
    const std::string base = kScene;
    const char alphabet[] = "{}[],:\"0123456789.-eE tnfalsu/x";
    int errors = 0;
    for (int i = 0; i < 3000; ++i) {
        std::string t = base;
        int edits = 1 + int(rng.next_u32() % 3);
        for (int k = 0; k < edits; ++k) {
            size_t at = rng.next_u32() % t.size();
            switch (rng.next_u32() % 3) {
            case 0: t[at] = alphabet[rng.next_u32() % (sizeof alphabet - 1)]; break;
            case 1: t.erase(at, 1 + rng.next_u32() % 8); break;
            default: t.insert(at, 1, alphabet[rng.next_u32() % (sizeof alphabet - 1)]); break;
            }
            if (t.empty()) t = "{";
        }
        try {
            Scene s = parse(t);
            Accel accel(s);  // whatever parses must also build
        } catch (const Error &) {
            ++errors;
        }
    }
    EXPECT_GT(errors, 2000);  // most edits break something, and say so
}

TEST(Scene, LoadsMeshFilesRelativeToTheScene) {
    char dir[] = "/tmp/vpgmm-scene-test.XXXXXX";
    ASSERT_TRUE(mkdtemp(dir));
    std::string d = dir;
    {
        std::ofstream obj(d + "/tet.obj");
        obj << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
        std::ofstream ply(d + "/quad.ply");
        ply << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
               "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
               "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
        std::ofstream scene(d + "/s.json");
        scene << R"({"media": {"m": {"sigma_s": 1, "sigma_a": 0}},
          "shapes": [{"type": "mesh", "file": "tet.obj", "interior": "m", "material": {"type": "interface"}},
                     {"type": "mesh", "file": "quad.ply", "material": {"type": "diffuse"}}],
          "lights": [{"type": "point", "position": [5, 5, 5], "power": 1}]})";
    }
    Scene s = load_scene(d + "/s.json");
    ASSERT_EQ(s.shapes.size(), 2u);
    EXPECT_TRUE(s.shapes[0].closed);
    EXPECT_TRUE(s.shapes[0].transition);
    EXPECT_EQ(s.shapes[0].interior, 0);
    EXPECT_EQ(s.shapes[1].mesh.triangles.size(), 2u);  // the quad, fan-triangulated
    EXPECT_FALSE(s.shapes[1].closed);

    Accel accel(s);
    EXPECT_EQ(accel.medium_at({0.1, 0.1, 0.1}), 0);  // inside the tetrahedron
    EXPECT_EQ(accel.medium_at({2, 2, 2}), kVacuum);  // outside
    SurfaceHit h;
    // From above, onto the slanted face x + y + z = 1 (the quad lies under the z = 0 face, a
    // tie that float rounding decides differently on different CPUs).
    ASSERT_TRUE(accel.intersect({{0.25, 0.25, 2}, {0, 0, -1}}, h));
    EXPECT_EQ(h.shape, 0);
    EXPECT_NEAR(h.t, 1.5, 1e-6);
    EXPECT_NEAR(h.ng.z, 1 / std::sqrt(3.0), 1e-6);  // outward
    EXPECT_TRUE(h.front);
    EXPECT_EQ(h.medium_after(kVacuum), 0);
    for (const char *f : {"/tet.obj", "/quad.ply", "/s.json"}) std::remove((d + f).c_str());
    rmdir(dir);
}

TEST(Accel, SpheresAreAnalyticInsideAndOut) {
    Scene s = parse(kScene);
    Accel accel(s);
    SurfaceHit h;
    ASSERT_TRUE(accel.intersect({{0, 1, 1.8}, {0, 0, -1}}, h));
    EXPECT_EQ(h.shape, 0);
    EXPECT_NEAR(h.t, 1.3, 1e-6);
    EXPECT_NEAR(h.p.z, 0.5, 1e-15);
    EXPECT_TRUE(h.front);
    EXPECT_EQ(h.medium_before(0), 0);
    EXPECT_EQ(h.medium_after(0), kVacuum);
    // From the centre outwards: a back-face hit at the radius.
    ASSERT_TRUE(accel.intersect({{0, 1, 0}, {0, 0, 1}}, h));
    EXPECT_NEAR(h.t, 0.5, 1e-6);
    EXPECT_FALSE(h.front);
    EXPECT_EQ(h.medium_after(kVacuum), 0);
    EXPECT_FALSE(accel.intersect({{0, 1, 1.8}, {0, 0, -1}}, h, 1.0));
    EXPECT_TRUE(accel.intersect({{0, 1, 1.8}, {0, 0, -1}}, h, 3.0));
    EXPECT_FALSE(accel.intersect({{0, 1, 1.8}, {0, 0, 1}}, h, 0.1));
    EXPECT_TRUE(accel.intersect({{0, 1, 1.8}, {0, 0, 1}}, h, 0.3));  // the region box
    // Media: fog inside the region, vacuum in the ball and outside the region.
    EXPECT_EQ(accel.medium_at({1, 1, 1}), 0);
    EXPECT_EQ(accel.medium_at({0, 1.1, 0}), kVacuum);
    EXPECT_EQ(accel.medium_at({5, 1, 0}), kVacuum);
    // The floor is hit from above, region box from inside.
    ASSERT_TRUE(accel.intersect({{1, 1, 1}, {0, -1, 0}}, h));
    EXPECT_EQ(h.shape, 1);
    EXPECT_NEAR(h.p.y, 0.0, 1e-12);
    ASSERT_TRUE(accel.intersect({{1.5, 1, 1}, {1, 0, 0}}, h));
    EXPECT_EQ(h.shape, 2);
    EXPECT_FALSE(h.front);
    EXPECT_EQ(h.medium_after(0), kVacuum);
}

// sphere_hit's early rejections (misses from outside without divisions) must keep every hit:
// rays passing 2^-20 of the radius inside the rim hit where the quadratic says, 2^-20 outside
// they miss; the origins and directions are floats, as Embree holds them.
TEST(Accel, SphereRimHitsSurviveTheEarlyRejections) {
    Scene s = parse(kScene);
    Accel accel(s);
    const double r = 0.5, eps = std::ldexp(1.0, -20);
    for (int sign : {1, -1}) {
        const double x_in = sign * r * (1 - eps), x_out = sign * r * (1 + eps);
        SurfaceHit h;
        ASSERT_TRUE(accel.intersect({{x_in, 1, 1.75}, {0, 0, -1}}, h)) << sign;
        EXPECT_EQ(h.shape, 0);
        EXPECT_NEAR(h.t, 1.75 - std::sqrt(r * r - x_in * x_in), 1e-5);
        ASSERT_TRUE(accel.intersect({{x_out, 1, 1.75}, {0, 0, -1}}, h));
        EXPECT_NE(h.shape, 0);  // the region box behind
        // Sideways from the side: y offsets, the ray along +x.
        ASSERT_TRUE(accel.intersect({{-1.5, 1 + x_in, 0}, {1, 0, 0}}, h));
        EXPECT_EQ(h.shape, 0);
        EXPECT_TRUE(h.front);
    }
    // Outside and moving away, just off the surface: no hit on the ball.
    SurfaceHit h;
    ASSERT_TRUE(accel.intersect({{0, 1, 0.5 + 1e-5}, {0, 0, 1}}, h));
    EXPECT_NE(h.shape, 0);
}

// A few spheres are tested after Embree's query, more inside it (accel.cpp): either way the
// nearest hit wins, whatever the shapes' order, and occlusion sees them.
TEST(Accel, NearestOfSeveralSpheresWithFewOrMany) {
    for (int extra : {0, 3}) {  // 3 spheres (after Embree), 6 (Embree's)
        std::string shapes;
        for (int i = 0; i < 3; ++i)
            shapes +=
                strprintf(R"({"type": "sphere", "center": [0, 0, %d], "radius": 0.3, "material": "m"},)", -i);
        for (int i = 0; i < extra; ++i)
            shapes +=
                strprintf(R"({"type": "sphere", "center": [%d, 3, 0], "radius": 0.3, "material": "m"},)", i);
        shapes.pop_back();
        Scene s = parse(R"({"materials": {"m": {"type": "diffuse"}}, "shapes": [)" + shapes +
                        R"(], "lights": [{"type": "point", "position": [0, 5, 0], "power": 1}]})");
        Accel accel(s);
        SurfaceHit h;
        ASSERT_TRUE(accel.intersect({{0, 0, 2}, {0, 0, -1}}, h)) << extra;
        EXPECT_EQ(h.shape, 0);
        EXPECT_NEAR(h.t, 1.7, 1e-6);
        ASSERT_TRUE(accel.intersect({{0, 0, -4}, {0, 0, 1}}, h));
        EXPECT_EQ(h.shape, 2);
        EXPECT_NEAR(h.t, 1.7, 1e-6);
        ASSERT_TRUE(accel.intersect({{0, 0, -0.5}, {0, 0, 1}}, h));  // between the first two
        EXPECT_EQ(h.shape, 0);
        EXPECT_TRUE(accel.intersect({{0, 0, -0.5}, {0, 0, 1}}, h, 0.3));
        EXPECT_FALSE(accel.intersect({{0, 0, -0.5}, {0, 0, 1}}, h, 0.1));
        EXPECT_FALSE(accel.intersect({{0.5, 0, 2}, {0, 0, -1}}, h));
    }
}

// Loose spheres (tested after Embree's query) see the float ray Embree hands its user geometry,
// so a scene's hits do not depend on how many spheres it has: every hit, bit for bit, from
// origins and directions that floats cannot hold (accel.cpp rounds the double ray again, through
// an empty asm: without it g++ 12.2 dropped the rounding of two coordinates).
TEST(Accel, LooseSpheresHitBitForBitWhatEmbreeSpheresHit) {
    const auto scene = [](int far) {
        std::string shapes =
            R"({"type": "sphere", "center": [0.55, 2.45, 0.2], "radius": 0.3, "material": "m"})";
        for (int i = 0; i < far; ++i)
            shapes += strprintf(
                R"(, {"type": "sphere", "center": [%d, 90, 0], "radius": 0.3, "material": "m"})", i);
        return parse(R"({"materials": {"m": {"type": "dielectric"}}, "shapes": [)" + shapes +
                     R"(], "lights": [{"type": "point", "position": [0, 5, 0], "power": 1}]})");
    };
    Scene few = scene(0), many = scene(5);
    Accel loose(few), embree(many);
    Rng rng(5, 0);
    int hits = 0;
    for (int i = 0; i < 4000; ++i) {
        // Outside (a spot light's rays) and inside (a refracted ray) the ball.
        const glm::dvec3 o = i % 2 ? glm::dvec3(1.1, 3.6, 0.4) + 0.01 * rng.uniform()
                                   : glm::dvec3(0.55, 2.45, 0.2) + 0.2 * (rng.uniform() - 0.5);
        const glm::dvec3 target(0.55 + 0.5 * (rng.uniform() - 0.5), 2.45 + 0.5 * (rng.uniform() - 0.5), 0.2);
        const Ray ray{o, glm::normalize(target - o)};
        SurfaceHit a, b;
        const bool ha = loose.intersect(ray, a), hb = embree.intersect(ray, b);
        ASSERT_EQ(ha, hb) << i;
        if (!ha) continue;
        ++hits;
        ASSERT_EQ(a.t, b.t) << i;
        ASSERT_EQ(a.p, b.p) << i;
    }
    EXPECT_GT(hits, 2000);
}

// Rectangles and boxes are tested as parallelograms, in double precision, while their quads
// are few (accel.cpp): they give the hits Embree gives on their triangles, for rays from
// every side, through the edges two faces of a box share, and for occlusion. The same shapes
// with enough far-away rectangles beside them go to Embree, the reference.
// Axis-aligned quads (a floor, a region's box) take a shorter path in accel.cpp: tested alike.
void loose_quads_hit_what_their_triangles_hit(const std::string &shapes) {
    std::string far;
    for (int i = 0; i < 4; ++i)
        far += strprintf(
            R"(, {"type": "rectangle", "center": [%d, 50, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1], "material": "m"})",
            i);
    const auto scene = [](const std::string &sh) {
        return parse(R"({"materials": {"m": {"type": "diffuse"}}, "shapes": [)" + sh +
                     R"(], "lights": [{"type": "point", "position": [0, 5, 0], "power": 1}]})");
    };
    Scene loose_scene = scene(shapes), embree_scene = scene(shapes + far);
    Accel loose(loose_scene), embree(embree_scene);
    Rng rng(3, 0);
    int hits = 0, ambiguous = 0;
    for (int i = 0; i < 20000; ++i) {
        const glm::dvec3 o(4 * rng.uniform() - 2, 4 * rng.uniform() - 2, 4 * rng.uniform() - 2);
        // Half the rays aim at a corner, an edge's or a face's midpoint of the box: its seams.
        glm::dvec3 target(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
        if (i % 2) {
            const auto &p = loose_scene.shapes[1].mesh.positions;
            target =
                0.5 * (glm::dvec3(p[rng.next_u32() % p.size()]) + glm::dvec3(p[rng.next_u32() % p.size()]));
        }
        if (glm::length(target - o) < 1e-3) continue;
        const Ray ray{o, glm::normalize(target - o)};
        SurfaceHit a, b;
        const bool ha = loose.intersect(ray, a), hb = embree.intersect(ray, b);
        // A ray that only grazes the edge or corner aimed at may touch it or not; Embree's
        // float hit moves along a ray at a glancing angle by its rounding over the cosine.
        const bool grazing =
            (ha && glm::length(a.p - target) < 1e-5) || (hb && glm::length(b.p - target) < 1e-5);
        const double slack = ha ? 1e-5 + 1e-6 / std::fabs(glm::dot(ray.d, a.ng)) : 0;
        if (ha != hb || (ha && glm::length(a.p - b.p) > slack)) {
            ++ambiguous;
            EXPECT_TRUE(grazing) << "ray " << i << ": loose " << ha << " at " << a.t << ", Embree " << hb
                                 << " at " << b.t;
            // Grazing only: a ray that goes on into the box past the seam must not slip through.
            SurfaceHit c;
            const bool enters =
                embree.intersect({target + 1e-3 * ray.d, ray.d}, c) && c.shape == 1 && !c.front;
            EXPECT_FALSE(enters) << "ray " << i << " slips into the box through a seam: loose " << ha;
            continue;
        }
        if (!ha) continue;
        ++hits;
        EXPECT_EQ(a.shape, b.shape) << i;
        EXPECT_NEAR(a.t, b.t, slack * (1 + b.t)) << i;
        // At the edge or corner aimed at, either face that meets there may be the one hit.
        if (glm::dot(a.ng, b.ng) < 1 - 1e-9 && glm::length(a.p - target) < 1e-5) continue;
        EXPECT_NEAR(glm::dot(a.ng, b.ng), 1.0, 1e-9) << i;
        EXPECT_EQ(a.front, b.front) << i;
    }
    EXPECT_GT(hits, 5000);
    EXPECT_LT(ambiguous, hits / 20);
}

TEST(Accel, LooseQuadsHitWhatTheirTrianglesHit) {
    loose_quads_hit_what_their_triangles_hit(
        R"({"type": "rectangle", "center": [0.2, -1, 0.1], "edge_u": [3, 0, 0.4], "edge_v": [0, 0.3, -2], "material": "m"},
           {"type": "box", "min": [-0.5, -0.4, -0.6], "max": [0.7, 0.5, 0.4], "material": "m",
            "transform": {"rotate": {"axis": [1, 2, 3], "angle": 25}, "translate": [0.1, 0.2, 0]}})");
}

TEST(Accel, LooseAxisAlignedQuadsHitWhatTheirTrianglesHit) {
    loose_quads_hit_what_their_triangles_hit(
        R"({"type": "rectangle", "center": [0.2, -1, 0.1], "edge_u": [3, 0, 0], "edge_v": [0, 0, -2], "material": "m"},
           {"type": "box", "min": [-0.5, -0.4, -0.6], "max": [0.7, 0.5, 0.4], "material": "m",
            "transform": {"translate": [0.1, 0.2, 0]}})");
}

// A surface lying on a face of the default medium's region (as formats/scene.md advises
// against, and tests/cli/render_pipeline.sh's light does) wins the tie with the face: a ray in
// the fog meets the floor under it and the light over it, not the face in front of them, and
// the light's point is in the fog.
TEST(Accel, ASurfaceOnTheRegionFaceWinsTheTie) {
    testing::internal::CaptureStderr();  // (the loader's warning about the floor)
    Scene s = parse(R"({"media": {"fog": {"sigma_s": 1, "sigma_a": 0}},
        "default_medium": {"medium": "fog", "region": {"min": [-1, 0, -1], "max": [1, 2, 1]}},
        "materials": {"m": {"type": "diffuse"}},
        "shapes": [{"name": "floor", "type": "rectangle", "center": [0, 0, 0], "edge_u": [2, 0, 0],
                    "edge_v": [0, 0, -2], "material": "m"}],
        "lights": [{"type": "rectangle", "center": [0, 2, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1], "power": 1}]})");
    testing::internal::GetCapturedStderr();
    Accel accel(s);
    ASSERT_EQ(s.shapes.size(), 3u);  // floor, the light's emitter, the region
    SurfaceHit h;
    ASSERT_TRUE(accel.intersect({{0.3, 1, 0.2}, {0, -1, 0}}, h));
    EXPECT_EQ(h.shape, 0);
    ASSERT_TRUE(accel.intersect({{0.1, 1, 0.2}, {0, 1, 0}}, h));
    EXPECT_EQ(h.shape, 1);
    ASSERT_TRUE(accel.intersect({{0.8, 1, 0.2}, {0, 1, 0}}, h));  // beside the light: the face
    EXPECT_EQ(h.shape, 2);
    EXPECT_EQ(accel.medium_at({0, 2, 0}), 0);
    EXPECT_EQ(accel.medium_at({0, 1, 0}), 0);
    EXPECT_EQ(accel.medium_at({0, 3, 0}), kVacuum);
    EXPECT_EQ(accel.medium_at({0, -1, 0}), kVacuum);
    // The same with a fog box of its own listed before the floor: the tie goes by kind, not
    // by the order of the shapes.
    Scene t = parse(R"({"media": {"fog": {"sigma_s": 1, "sigma_a": 0}},
        "materials": {"m": {"type": "diffuse"}},
        "shapes": [{"type": "box", "min": [-1, 0, -1], "max": [1, 2, 1], "interior": "fog", "material": {"type": "interface"}},
                   {"name": "floor", "type": "rectangle", "center": [0, 0, 0], "edge_u": [2, 0, 0],
                    "edge_v": [0, 0, -2], "material": "m"}],
        "lights": [{"type": "point", "position": [0, 1, 0], "power": 1}]})");
    Accel box_first(t);
    ASSERT_TRUE(box_first.intersect({{0.3, 1, 0.2}, {0, -1, 0}}, h));
    EXPECT_EQ(h.shape, 1);
}

// A floor lying on the region's bottom face is a coincident surface (the smoke's floor was):
// the scene loads, with a warning that names the shape and the face; a floor below the
// face, or a shape that only touches the face's edge, gets none.
TEST(Scene, ShapeOnTheRegionFaceIsWarnedAbout) {
    const auto stderr_of = [](double floor_y, double floor_x) {
        testing::internal::CaptureStderr();
        parse(strprintf(R"({"media": {"fog": {"sigma_s": 1, "sigma_a": 0}},
            "default_medium": {"medium": "fog", "region": {"min": [-1, 0, -1], "max": [1, 2, 1]}},
            "materials": {"m": {"type": "diffuse"}},
            "shapes": [{"name": "floor", "type": "rectangle", "center": [%g, %g, 0], "edge_u": [2, 0, 0],
                        "edge_v": [0, 0, -2], "material": "m"}],
            "lights": [{"type": "point", "position": [0, 1, 0], "power": 1}]})",
                        floor_x, floor_y));
        return testing::internal::GetCapturedStderr();
    };
    const std::string on = stderr_of(0, 0);
    EXPECT_NE(on.find("shape 'floor' lies on the default medium's region, in its face y = 0"),
              std::string::npos)
        << on;
    EXPECT_EQ(stderr_of(-0.05, 0), "");
    EXPECT_EQ(stderr_of(0, 2), "");  // beside the face, sharing only its edge x = 1
}

TEST(Scene, AreaLightsAreShapesBeforeTheRegion) {
    // Scene version 2: rectangle and sphere lights become Emitter shapes after the file's
    // shapes; delta lights do not; the default medium's region stays the last shape.
    Scene s = parse(R"({"media": {"fog": {"sigma_s": 1, "sigma_a": 0}},
        "default_medium": {"medium": "fog", "region": {"min": [-5, -5, -5], "max": [5, 5, 5]}},
        "materials": {"m": {"type": "diffuse"}},
        "shapes": [{"type": "sphere", "radius": 1, "center": [3, 0, 0], "material": "m"}],
        "lights": [{"type": "point", "position": [0, 2, 0], "power": 1},
                   {"type": "rectangle", "center": [0, 3, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 2], "power": 1},
                   {"type": "sphere", "center": [-2, 0, 0], "radius": 0.5, "power": 1}]})");
    ASSERT_EQ(s.shapes.size(), 4u);
    EXPECT_EQ(s.shapes[0].light, -1);
    EXPECT_EQ(s.shapes[1].light, 1);
    EXPECT_EQ(s.shapes[1].type, ShapeType::Rectangle);
    EXPECT_EQ(s.shapes[2].light, 2);
    EXPECT_TRUE(s.shapes[2].is_sphere());
    EXPECT_DOUBLE_EQ(s.shapes[2].radius, 0.5);
    EXPECT_EQ(s.materials[size_t(s.shapes[1].material)].type, MaterialType::Emitter);
    EXPECT_FALSE(s.shapes[1].transition);
    EXPECT_EQ(s.shapes.back().type, ShapeType::Region);
    EXPECT_DOUBLE_EQ(s.lights[1].area(), 2.0);
    EXPECT_NEAR(s.lights[2].radiance().x, 1 / (M_PI * M_PI), 1e-15);
    // Rays hit them, with the light's index; the rectangle's emitting side faces -y.
    Accel a(s);
    SurfaceHit h;
    ASSERT_TRUE(a.intersect({{0, 0, 0}, {0, 1, 0}}, h));
    EXPECT_EQ(h.light, 1);
    EXPECT_TRUE(h.front);
    EXPECT_NEAR(h.t, 3, 1e-6);
    // The light sits in the fog: a light is no medium boundary.
    EXPECT_EQ(a.medium_at({0, 2.5, 0}), a.medium_at({0, 3.5, 0}));
}

// Values Embree cannot take (it aborts on ray origins beyond ~1.8e18) or that overflow in the
// estimators are refused with their JSON pointer and the limit (scene.h, formats/scene.md).
TEST(Scene, RefusesValuesBeyondTheNumericLimits) {
    const std::string point = R"({"type": "point", "position": [0, 0, 0], "power": 1})";
    auto with_light = [](const std::string &light, const std::string &rest = "") {
        return R"({)" + rest + R"("lights": [)" + light + "]}";
    };
    EXPECT_EQ(parse_error(with_light(R"({"type": "point", "position": [2e18, 0, 0], "power": 1})")),
              "t.json: /lights/0: the light reaches x = 2e+18, beyond the limit of scene coordinates "
              "(|x| <= 1e+09)");
    EXPECT_NE(
        parse_error(with_light(R"({"type": "sphere", "center": [0, 0, 0], "radius": 1e300, "power": 1})"))
            .find("t.json: /lights/0: the light reaches x = -1e+300"),
        std::string::npos);
    EXPECT_NE(parse_error(with_light(R"({"type": "directional", "center": [0, 0, 0], "direction": [0, -1, 0],
                                          "radius": 1e20, "power": 1})"))
                  .find("t.json: /lights/0: "),
              std::string::npos);
    EXPECT_EQ(parse_error(with_light(point, R"("camera": {"position": [1e30, 0, 0], "look_at": [0, 0, 0],
                                     "fov": 40, "resolution": [4, 4]}, )")),
              "t.json: /camera/position: x = 1e+30 is beyond the limit of scene coordinates (|x| <= 1e+09)");
    // Interpolation between keyframes -1e308 and 1e308 would overflow to inf; it does not, and
    // the result is then held to the coordinate limit.
    const std::string keyed = R"({"type": "point", "power": 1, "position": {"keyframes": [
        {"frame": 0, "value": [-1e308, 0, 0]}, {"frame": 10, "value": [1e308, 0, 0]}]}})";
    EXPECT_NE(parse_error(with_light(keyed)).find("t.json: /lights/0: the light reaches x = -1e+308"),
              std::string::npos);
    try {
        parse_scene(with_light(keyed), "t.json", "", 3);
        ADD_FAILURE() << "accepted";
    } catch (const Error &e) {
        // About -4e307 (0.7 * -1e308 + 0.3 * 1e308), finite.
        EXPECT_NE(std::string(e.what()).find("/lights/0: the light reaches x = -3.99"), std::string::npos)
            << e.what();
        EXPECT_NE(std::string(e.what()).find("e+307, beyond"), std::string::npos) << e.what();
    }
    // Item 10 of issue 13: a default region wider than Embree handles changed the physics silently.
    EXPECT_EQ(parse_error(with_light(point, R"("media": {"f": {"sigma_s": 1, "sigma_a": 0}},
        "default_medium": {"medium": "f", "region": {"min": [-1e20, -1, -1], "max": [1, 1, 1]}}, )")),
              "t.json: /default_medium/region: the region reaches x = -1e+20, beyond the limit of scene "
              "coordinates (|x| <= 1e+09)");
    EXPECT_EQ(parse_error(with_light(R"({"type": "sphere", "center": [0, 0, 0], "radius": 1, "power": 1,
        "transform": {"translate": [0, 0, 1e9]}})")),
              "t.json: /lights/0: the light reaches z = 1000000001, beyond the limit of scene coordinates "
              "(|z| <= 1e+09)");
    EXPECT_EQ(parse_error(with_light(point, R"("shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1],
        "material": {"type": "absorber"}, "transform": {"scale": 2e9}}], )")),
              "t.json: /shapes/0: the shape reaches x = 2e+09, beyond the limit of scene coordinates "
              "(|x| <= 1e+09)");
    EXPECT_NE(parse_error(with_light(point, R"("shapes": [{"type": "sphere", "radius": 2e9,
        "material": {"type": "absorber"}}], )"))
                  .find("t.json: /shapes/0: the sphere reaches"),
              std::string::npos);
    // Printed so that the value differs visibly from the limit it exceeds.
    EXPECT_EQ(
        parse_error(with_light(R"({"type": "sphere", "center": [1e9, 0, 0], "radius": 1e-6, "power": 1})")),
        "t.json: /lights/0: the light reaches x = 1000000000.000001, beyond the limit of scene "
        "coordinates (|x| <= 1e+09)");
    // Powers, coefficients and cone angles that gave NaN or inf pixels.
    EXPECT_EQ(parse_error(with_light(R"({"type": "point", "position": [0, 0, 0], "power": 1e308})")),
              "t.json: /lights/0/power: every channel must lie in [0, 1e+20] (got 1e+308)");
    EXPECT_EQ(parse_error(with_light(R"({"type": "spot", "position": [0, 0, 0], "direction": [0, -1, 0],
                                         "cone_angle": 1e-300, "power": 1})")),
              "t.json: /lights/0/cone_angle: must be >= 0.01 (got 1e-300)");
    EXPECT_EQ(parse_error(with_light(point, R"("media": {"f": {"sigma_s": [1, 1e308, 1], "sigma_a": 0}}, )")),
              "t.json: /media/f/sigma_s: every channel must lie in [0, 1e+09] (got 1e+308)");
    EXPECT_EQ(parse_error(with_light(point, R"("media": {"f": {"sigma_s": 1, "sigma_a": 2e9}}, )")),
              "t.json: /media/f/sigma_a: every channel must lie in [0, 1e+09] (got 2e+09)");
    EXPECT_NE(
        parse_error(with_light(R"({"type": "sphere", "center": [0, 0, 0], "radius": 1e-160, "power": 1})"))
            .find("t.json: /lights/0: the light's radiance"),
        std::string::npos);
    // At the limits everything parses.
    Scene ok = parse(
        with_light(R"({"type": "spot", "position": [0, 0, -1e9], "direction": [0, 0, 1],
        "cone_angle": 0.01, "power": 1e20})",
                   R"("media": {"f": {"sigma_s": 1e9, "sigma_a": 1e9}}, "camera": {"position": [1e9, 0, 0],
        "look_at": [-1e9, 0, 0], "fov": 40, "resolution": [4, 4]}, )"));
    EXPECT_EQ(ok.lights[0].power, Rgb(1e20));
}

}  // namespace
}  // namespace vp
