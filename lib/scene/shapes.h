// Scene geometry after loading: every shape is an analytic sphere or a triangle mesh in
// world coordinates (transforms and animation already applied), with outward normals.
// The builders here turn scene-file primitives (rectangle, box, bumpy sphere, water
// heightfield, mesh files) into meshes; lib/accel.h puts them into Embree.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace vp {

// Triangles wound counter-clockwise seen from the outside: the geometric normal
// (v1 - v0) x (v2 - v0) points out. Vertex normals are optional (smooth shading); when
// present there is one per position.
struct TriangleMesh {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;
    std::vector<glm::uvec3> triangles;

    size_t size() const { return triangles.size(); }
    void append(const TriangleMesh &other);
    // Number of edges not shared by exactly two triangles (0 for a closed 2-manifold).
    size_t open_edges() const;
    // Axis-aligned bounds; false if empty.
    bool bounds(glm::dvec3 &lo, glm::dvec3 &hi) const;
};

enum class ShapeType { Sphere, Rectangle, Box, Mesh, BumpySphere, Heightfield, Region };

struct Shape {
    std::string name;  // from the scene ("name") or "shapes[i]"
    ShapeType type = ShapeType::Mesh;
    int material = -1;  // index into Scene::materials
    // Medium interface (lib/medium.h). transition false: crossing keeps the ray's medium.
    bool transition = false;
    int interior = -1, exterior = -1;  // medium indices or kVacuum, when transition
    bool closed = false;               // bounds a volume (sphere, box, bumpy sphere, closed mesh)
    int light = -1;  // the area light (index into Scene::lights) this shape is the surface of

    // Sphere only: analytic geometry.
    glm::dvec3 center{0.0};
    double radius = 0;
    // Every other type.
    TriangleMesh mesh;

    bool is_sphere() const { return type == ShapeType::Sphere; }
};

// Triangles of any shape, for rasterisers: a sphere becomes an icosphere of
// `sphere_subdivisions` levels, meshes are returned as they are.
TriangleMesh tessellate(const Shape &s, int sphere_subdivisions = 5);

// The parallelogram center +- edge_u/2 +- edge_v/2 (full edge vectors); one-sided normal
// along edge_u x edge_v.
TriangleMesh make_rectangle(const glm::dvec3 &center, const glm::dvec3 &edge_u, const glm::dvec3 &edge_v);
// Axis-aligned box [lo, hi], normals out (or in, for `inward`).
TriangleMesh make_box(const glm::dvec3 &lo, const glm::dvec3 &hi, bool inward = false);
// Icosphere with `subdivisions` levels (20 * 4^s triangles), vertex normals.
TriangleMesh make_icosphere(const glm::dvec3 &center, double radius, int subdivisions);

// Procedural displaced sphere: radius(w) = R (1 + amplitude * noise(frequency * w)), with
// fractal gradient noise of `octaves` octaves, seeded, on an icosphere; smooth normals.
struct BumpySphereParams {
    glm::dvec3 center{0.0};
    double radius = 1;
    double amplitude = 0.1;  // relative to the radius
    double frequency = 3;    // bumps per unit of the unit sphere
    int octaves = 2;
    uint64_t seed = 1;
    int subdivisions = 6;
};
TriangleMesh make_bumpy_sphere(const BumpySphereParams &p);
double bumpy_sphere_radius(const BumpySphereParams &p, const glm::dvec3 &unit_dir);

// Water surface: a heightfield y = center.y + sum_i a_i sin(k_i . (x, z) - w_i t + phi_i)
// over the rectangle center +- size/2 in x and z, sampled on a (nx+1) x (nz+1) grid, with
// analytic normals pointing up. Deep-water dispersion w = sqrt(g |k|), g = 9.81.
struct Wave {
    double amplitude = 0.01;
    double wavelength = 1;
    glm::dvec2 direction{1, 0};  // unit, in (x, z)
    double phase = 0;
};
struct HeightfieldParams {
    glm::dvec3 center{0.0};
    glm::dvec2 size{10, 10};
    int nx = 256, nz = 256;
    double time = 0;
    double gravity = 9.81;
    std::vector<Wave> waves;
    // With a bottom (a y level below the lowest trough), the mesh is a closed water body:
    // the surface, vertical walls under its border and a flat bottom, all facing out.
    bool closed = false;
    double bottom = 0;
};
TriangleMesh make_heightfield(const HeightfieldParams &p);
// Lowest possible height: center.y - sum of the amplitudes.
double heightfield_min(const HeightfieldParams &p);
// A reproducible set of `count` waves with wavelengths spread log-uniformly over
// [lambda_min, lambda_max], directions within `spread_degrees` of `wind`, amplitudes
// proportional to wavelength (constant steepness) scaled so the RMS height is `rms_height`.
std::vector<Wave> random_waves(int count, uint64_t seed, double lambda_min, double lambda_max,
                               const glm::dvec2 &wind, double spread_degrees, double rms_height);

}  // namespace vp
