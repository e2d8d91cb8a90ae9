#include "scene/shapes.h"

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <unistd.h>
#include <fstream>

#include <gtest/gtest.h>

#include "util/error.h"
#include "scene/mesh_io.h"
#include "util/rng.h"

namespace vp {
namespace {

// Signed volume by the divergence theorem: positive iff the triangles face outwards.
double signed_volume(const TriangleMesh &m) {
    double v = 0;
    for (const auto &t : m.triangles)
        v += glm::dot(glm::dvec3(m.positions[t[0]]),
                      glm::cross(glm::dvec3(m.positions[t[1]]), glm::dvec3(m.positions[t[2]]))) /
             6.0;
    return v;
}

TEST(Shapes, ClosedShapesAreClosedAndFaceOut) {
    TriangleMesh box = make_box({-1, 0, 2}, {1, 3, 3});
    EXPECT_EQ(box.open_edges(), 0u);
    EXPECT_NEAR(signed_volume(box), 2 * 3 * 1, 1e-5);
    EXPECT_NEAR(signed_volume(make_box({0, 0, 0}, {1, 1, 1}, true)), -1, 1e-6);
    TriangleMesh ico = make_icosphere({0, 0, 0}, 2, 4);
    EXPECT_EQ(ico.triangles.size(), 20u * 256u);
    // Each edge's midpoint made once and shared by its two faces: V - E + F = 2 with E = 3F/2.
    EXPECT_EQ(ico.positions.size(), 10u * 256u + 2u);
    EXPECT_EQ(ico.open_edges(), 0u);
    // Inscribed polyhedron: slightly less than the ball (0.2 % at 4 subdivisions).
    EXPECT_NEAR(signed_volume(ico), 4.0 / 3.0 * 3.14159265 * 8 * 0.998, 0.03);
    BumpySphereParams bp;
    bp.radius = 1;
    bp.amplitude = 0.2;
    bp.subdivisions = 4;
    TriangleMesh bumpy = make_bumpy_sphere(bp);
    EXPECT_EQ(bumpy.open_edges(), 0u);
    EXPECT_GT(signed_volume(bumpy), 0);
    double rmin = 1e9, rmax = 0;
    for (size_t i = 0; i < bumpy.positions.size(); ++i) {
        double r = glm::length(glm::dvec3(bumpy.positions[i]));
        rmin = std::min(rmin, r);
        rmax = std::max(rmax, r);
        EXPECT_NEAR(r, bumpy_sphere_radius(bp, glm::normalize(glm::dvec3(bumpy.positions[i]))), 1e-5);
        // Smooth normals point roughly outwards.
        EXPECT_GT(glm::dot(glm::dvec3(bumpy.normals[i]), glm::dvec3(bumpy.positions[i])), 0);
    }
    EXPECT_GE(rmin, 0.8 - 1e-6);
    EXPECT_LE(rmax, 1.2 + 1e-6);
    EXPECT_GT(rmax - rmin, 0.1);  // really bumpy
    EXPECT_EQ(make_rectangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0}).open_edges(), 4u);
}

TEST(Shapes, HeightfieldMatchesItsWaves) {
    HeightfieldParams p;
    p.center = {1, -2, 3};
    p.size = {4, 2};
    p.nx = 40;
    p.nz = 20;
    p.time = 0.7;
    p.waves = {{0.1, 1.5, glm::normalize(glm::dvec2(1, 1)), 0.3}};
    TriangleMesh m = make_heightfield(p);
    ASSERT_EQ(m.positions.size(), 41u * 21u);
    double k = 2 * 3.14159265358979 / 1.5, w = std::sqrt(9.81 * k);
    for (size_t i = 0; i < m.positions.size(); i += 37) {
        glm::dvec3 q(m.positions[i]);
        glm::dvec2 kd = k * p.waves[0].direction;
        double arg = kd.x * q.x + kd.y * q.z - w * p.time + 0.3;
        EXPECT_NEAR(q.y, -2 + 0.1 * std::sin(arg), 1e-5);
        glm::dvec3 n =
            glm::normalize(glm::dvec3(-0.1 * std::cos(arg) * kd.x, 1, -0.1 * std::cos(arg) * kd.y));
        EXPECT_NEAR(glm::dot(n, glm::dvec3(m.normals[i])), 1.0, 1e-6);
    }
    for (const auto &t : m.triangles) {
        glm::dvec3 n = glm::cross(glm::dvec3(m.positions[t[1]] - m.positions[t[0]]),
                                  glm::dvec3(m.positions[t[2]] - m.positions[t[0]]));
        ASSERT_GT(n.y, 0);  // wound to face up
    }
    // Closed into a water body: watertight, outward, volume = area x (mean height - bottom).
    p.closed = true;
    p.bottom = -3;
    TriangleMesh body = make_heightfield(p);
    EXPECT_EQ(body.open_edges(), 0u);
    EXPECT_EQ(body.normals.size(), body.positions.size());
    EXPECT_NEAR(signed_volume(body), 4 * 2 * (1.0 + 0.0), 0.02);  // waves average out to ~0
    auto waves = random_waves(32, 7, 0.5, 4, {1, 0}, 30, 0.05);
    double s2 = 0;
    for (const Wave &wv : waves) {
        s2 += 0.5 * wv.amplitude * wv.amplitude;
        EXPECT_GE(wv.wavelength, 0.5);
        EXPECT_LE(wv.wavelength, 4);
        EXPECT_GE(wv.direction.x, std::cos(30.0 * 3.14159265 / 180) - 1e-9);
    }
    EXPECT_NEAR(std::sqrt(s2), 0.05, 1e-12);
}

std::string write_file(const std::string &name, const std::string &bytes) {
    std::string path = "/tmp/vpgmm-mesh-test-" + std::to_string(::getpid()) + "-" + name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
}

std::string load_error(const std::string &path) {
    try {
        load_mesh(path);
    } catch (const Error &e) {
        return e.what();
    }
    return "";
}

TEST(MeshIo, PlyAsciiAndBinaryAgree) {
    std::string header =
        "element vertex 3\nproperty float x\nproperty float y\nproperty double z\n"
        "property uchar red\nelement face 1\nproperty list uchar uint vertex_indices\n"
        "end_header\n";
    std::string a = write_file("a.ply", "ply\nformat ascii 1.0\ncomment test\n" + header +
                                            "0 0 0 255\n1 0 0 0\n0 1 0.5 7\n3 0 1 2\n");
    std::string le = "ply\nformat binary_little_endian 1.0\n" + header,
                be = "ply\nformat binary_big_endian 1.0\n" + header;
    auto put = [](std::string &s, const void *p, size_t n, bool big) {
        std::string b(static_cast<const char *>(p), n);
        if (big) std::reverse(b.begin(), b.end());
        s += b;
    };
    for (bool big : {false, true}) {
        std::string &s = big ? be : le;
        float v[3][2] = {{0, 0}, {1, 0}, {0, 1}};
        double z[3] = {0, 0, 0.5};
        for (int i = 0; i < 3; ++i) {
            put(s, &v[i][0], 4, big);
            put(s, &v[i][1], 4, big);
            put(s, &z[i], 8, big);
            s += char(1);
        }
        s += char(3);
        for (uint32_t i = 0; i < 3; ++i) put(s, &i, 4, big);
    }
    std::string l = write_file("le.ply", le), b = write_file("be.ply", be);
    for (const std::string &p : {a, l, b}) {
        TriangleMesh m = load_mesh(p);
        ASSERT_EQ(m.positions.size(), 3u) << p;
        ASSERT_EQ(m.triangles.size(), 1u);
        EXPECT_EQ(m.positions[2], glm::vec3(0, 1, 0.5f)) << p;
        EXPECT_EQ(m.triangles[0], glm::uvec3(0, 1, 2));
    }
    std::string bad = write_file("bad.ply",
                                 "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                 "property float y\nproperty float z\nelement face 1\n"
                                 "property list uchar int vertex_indices\nend_header\n0 0 0\n3 0 1 2\n");
    EXPECT_EQ(load_error(bad), bad + ": face refers to vertex 2 but there are 1");
    std::string trunc = write_file("trunc.ply", le.substr(0, le.size() - 3));
    EXPECT_EQ(load_error(trunc), trunc + ": truncated in face 1");
    std::string obj =
        write_file("q.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 2\nf 1//1 2//1 3//1 4//1\n");
    TriangleMesh q = load_mesh(obj);
    EXPECT_EQ(q.triangles.size(), 2u);
    ASSERT_EQ(q.normals.size(), 4u);
    EXPECT_EQ(q.normals[0], glm::vec3(0, 0, 1));
    // An index beyond int is reported as written, not wrapped into a negative vertex number.
    std::string big = write_file("big.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4000000000\n");
    EXPECT_EQ(load_error(big), big + ": line 4: face index 4000000000 is out of range (at most 2147483647)");
    std::remove(big.c_str());
    // Damaged copies of the three PLYs give vp::Error or a mesh, never a crash (ASan run).
    Rng rng(2, 9);
    int errors = 0;
    for (int i = 0; i < 1500; ++i) {
        std::string t = (i % 3 == 0) ? std::string("ply\nformat ascii 1.0\ncomment test\n") + header +
                                           "0 0 0 255\n1 0 0 0\n0 1 0.5 7\n3 0 1 2\n"
                                     : (i % 3 == 1 ? le : be);
        for (int k = 0; k < 1 + int(rng.next_u32() % 3); ++k) {
            size_t at = rng.next_u32() % t.size();
            if (rng.next_u32() % 2)
                t[at] = char(rng.next_u32());
            else
                t.erase(at, 1 + rng.next_u32() % 4);
            if (t.empty()) t = "p";
        }
        std::string path = write_file("fuzz.ply", t);
        try {
            TriangleMesh m = load_mesh(path);
            for (const auto &tri : m.triangles)
                for (int c = 0; c < 3; ++c) ASSERT_LT(tri[c], m.positions.size());
        } catch (const Error &) {
            ++errors;
        }
        std::remove(path.c_str());
    }
    EXPECT_GT(errors, 500);
    for (const std::string &p : {a, l, b, bad, trunc, obj}) std::remove(p.c_str());
}

}  // namespace
}  // namespace vp
