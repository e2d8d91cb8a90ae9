#include "scene/shapes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <unordered_map>

#include "util/rng.h"
#include "util/sampling.h"

namespace vp {

void TriangleMesh::append(const TriangleMesh &o) {
    uint32_t base = uint32_t(positions.size());
    bool keep_normals = (normals.size() == positions.size()) && (o.normals.size() == o.positions.size());
    if (!keep_normals) normals.clear();
    positions.insert(positions.end(), o.positions.begin(), o.positions.end());
    if (keep_normals) normals.insert(normals.end(), o.normals.begin(), o.normals.end());
    for (const glm::uvec3 &t : o.triangles) triangles.push_back(t + glm::uvec3(base));
}

size_t TriangleMesh::open_edges() const {
    // Weld exactly equal positions first: split vertices (flat faces, OBJ seams) must not
    // count as holes.
    struct Hash {
        size_t operator()(const glm::vec3 &v) const {
            size_t h = std::hash<float>()(v.x);
            h = h * 1000003u ^ std::hash<float>()(v.y);
            return h * 1000003u ^ std::hash<float>()(v.z);
        }
    };
    std::unordered_map<glm::vec3, uint32_t, Hash> id;
    std::vector<uint32_t> weld(positions.size());
    for (size_t i = 0; i < positions.size(); ++i)
        weld[i] = id.emplace(positions[i], uint32_t(id.size())).first->second;
    std::map<std::pair<uint32_t, uint32_t>, int> edges;
    for (const glm::uvec3 &t : triangles)
        for (int k = 0; k < 3; ++k) {
            uint32_t a = weld[t[k]], b = weld[t[(k + 1) % 3]];
            if (a == b) continue;  // degenerate triangle edge
            ++edges[{std::min(a, b), std::max(a, b)}];
        }
    size_t open = 0;
    for (const auto &e : edges) open += (e.second != 2);
    return open;
}

bool TriangleMesh::bounds(glm::dvec3 &lo, glm::dvec3 &hi) const {
    if (positions.empty()) return false;
    lo = hi = glm::dvec3(positions[0]);
    for (const glm::vec3 &p : positions) {
        lo = glm::min(lo, glm::dvec3(p));
        hi = glm::max(hi, glm::dvec3(p));
    }
    return true;
}

TriangleMesh tessellate(const Shape &s, int sphere_subdivisions) {
    return s.is_sphere() ? make_icosphere(s.center, s.radius, sphere_subdivisions) : s.mesh;
}

TriangleMesh make_rectangle(const glm::dvec3 &c, const glm::dvec3 &u, const glm::dvec3 &v) {
    TriangleMesh m;
    m.positions = {glm::vec3(c - 0.5 * u - 0.5 * v), glm::vec3(c + 0.5 * u - 0.5 * v),
                   glm::vec3(c + 0.5 * u + 0.5 * v), glm::vec3(c - 0.5 * u + 0.5 * v)};
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    return m;
}

TriangleMesh make_box(const glm::dvec3 &lo, const glm::dvec3 &hi, bool inward) {
    glm::dvec3 c = 0.5 * (lo + hi), e = hi - lo;
    glm::dvec3 X(e.x, 0, 0), Y(0, e.y, 0), Z(0, 0, e.z);
    TriangleMesh m;
    // Each face as (centre, u, v) with u x v pointing out.
    const std::array<std::array<glm::dvec3, 3>, 6> faces = {{
        {c + 0.5 * X, Y, Z},
        {c - 0.5 * X, Z, Y},
        {c + 0.5 * Y, Z, X},
        {c - 0.5 * Y, X, Z},
        {c + 0.5 * Z, X, Y},
        {c - 0.5 * Z, Y, X},
    }};
    for (const auto &f : faces)
        m.append(inward ? make_rectangle(f[0], f[2], f[1]) : make_rectangle(f[0], f[1], f[2]));
    return m;
}

namespace {
// Unit icosphere: vertices on the unit sphere, triangles wound outward.
void unit_icosphere(int subdivisions, std::vector<glm::dvec3> &v, std::vector<glm::uvec3> &f) {
    const double t = (1.0 + std::sqrt(5.0)) / 2.0;
    v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
         {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
    for (auto &p : v) p = glm::normalize(p);
    f = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
         {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
         {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    // Every vertex's room up front (each level's faces get theirs below): growth by doubling
    // would copy them and touch fresh pages at each level (page faults are dear in a VM,
    // docs/method.md §5.7).
    size_t nv = 12, nf = 20;
    for (int s = 0; s < subdivisions; ++s) nv += 3 * nf / 2, nf *= 4;
    v.reserve(nv);
    for (int s = 0; s < subdivisions; ++s) {
        // Each edge's midpoint, made at its first face (so the vertices keep their order): an
        // open-addressing table of the edges, 3/2 a face, where a std::map was a tenth of a
        // bumpy sphere's scene load (82 000 faces at 6 subdivisions, every photon-shoot and
        // gmm-render start).
        size_t cap = 1;
        while (cap < 4 * f.size()) cap *= 2;
        std::vector<uint64_t> keys(cap, ~uint64_t(0));
        std::vector<uint32_t> vals(cap);
        auto midpoint = [&](uint32_t a, uint32_t b) {
            const uint64_t key = uint64_t(std::min(a, b)) << 32 | std::max(a, b);
            size_t h = size_t((key * 0x9e3779b97f4a7c15ull) >> 32) & (cap - 1);
            for (; keys[h] != ~uint64_t(0); h = (h + 1) & (cap - 1))
                if (keys[h] == key) return vals[h];
            v.push_back(glm::normalize(v[a] + v[b]));
            keys[h] = key;
            return vals[h] = uint32_t(v.size() - 1);
        };
        std::vector<glm::uvec3> g;
        g.reserve(f.size() * 4);
        for (const auto &tri : f) {
            uint32_t a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
            g.push_back({tri[0], a, c});
            g.push_back({tri[1], b, a});
            g.push_back({tri[2], c, b});
            g.push_back({a, b, c});
        }
        f.swap(g);
    }
}

// Area-weighted vertex normals from the faces.
std::vector<glm::vec3> vertex_normals(const std::vector<glm::dvec3> &p, const std::vector<glm::uvec3> &f) {
    std::vector<glm::dvec3> n(p.size(), glm::dvec3(0.0));
    for (const auto &t : f) {
        glm::dvec3 fn = glm::cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]);
        for (int k = 0; k < 3; ++k) n[t[k]] += fn;
    }
    std::vector<glm::vec3> out(p.size());
    for (size_t i = 0; i < p.size(); ++i) out[i] = glm::vec3(glm::normalize(n[i]));
    return out;
}

// Improved gradient noise (Perlin 2002) with a seeded permutation; values in about [-1, 1].
class GradientNoise {
public:
    explicit GradientNoise(uint64_t seed) {
        std::iota(perm_, perm_ + 256, 0);
        Rng rng(seed, 0x6e6f697365ull);
        for (int i = 255; i > 0; --i) std::swap(perm_[i], perm_[rng.next_u32() % uint32_t(i + 1)]);
        for (int i = 0; i < 256; ++i) perm_[256 + i] = perm_[i];
    }
    double operator()(glm::dvec3 p) const {
        glm::dvec3 fl = glm::floor(p);
        int X = int(fl.x) & 255, Y = int(fl.y) & 255, Z = int(fl.z) & 255;
        p -= fl;
        double u = fade(p.x), v = fade(p.y), w = fade(p.z);
        int A = perm_[X] + Y, AA = perm_[A] + Z, AB = perm_[A + 1] + Z;
        int B = perm_[X + 1] + Y, BA = perm_[B] + Z, BB = perm_[B + 1] + Z;
        auto L = [](double t, double a, double b) { return a + t * (b - a); };
        return L(
            w,
            L(v, L(u, grad(perm_[AA], p.x, p.y, p.z), grad(perm_[BA], p.x - 1, p.y, p.z)),
              L(u, grad(perm_[AB], p.x, p.y - 1, p.z), grad(perm_[BB], p.x - 1, p.y - 1, p.z))),
            L(v, L(u, grad(perm_[AA + 1], p.x, p.y, p.z - 1), grad(perm_[BA + 1], p.x - 1, p.y, p.z - 1)),
              L(u, grad(perm_[AB + 1], p.x, p.y - 1, p.z - 1),
                grad(perm_[BB + 1], p.x - 1, p.y - 1, p.z - 1))));
    }

private:
    static double fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }
    static double grad(int h, double x, double y, double z) {
        h &= 15;
        double u = h < 8 ? x : y, v = h < 4 ? y : (h == 12 || h == 14 ? x : z);
        return ((h & 1) ? -u : u) + ((h & 2) ? -v : v);
    }
    int perm_[512];
};

double fbm(const GradientNoise &noise, const glm::dvec3 &p, int octaves) {
    double sum = 0, amp = 1, freq = 1, norm = 0;
    for (int o = 0; o < octaves; ++o) {
        sum += amp * noise(p * freq);
        norm += amp;
        amp *= 0.5;
        freq *= 2;
    }
    return norm > 0 ? sum / norm : 0;
}
}  // namespace

TriangleMesh make_icosphere(const glm::dvec3 &center, double radius, int subdivisions) {
    std::vector<glm::dvec3> v;
    std::vector<glm::uvec3> f;
    unit_icosphere(subdivisions, v, f);
    TriangleMesh m;
    m.triangles = f;
    for (const auto &p : v) {
        m.positions.push_back(glm::vec3(center + radius * p));
        m.normals.push_back(glm::vec3(p));
    }
    return m;
}

double bumpy_sphere_radius(const BumpySphereParams &p, const glm::dvec3 &w) {
    GradientNoise noise(p.seed);
    // The offset keeps the sphere away from the noise lattice's zero at the origin.
    return p.radius *
           (1.0 + p.amplitude * fbm(noise, w * p.frequency + glm::dvec3(17.3, 5.1, 9.7), p.octaves));
}

TriangleMesh make_bumpy_sphere(const BumpySphereParams &p) {
    std::vector<glm::dvec3> v;
    std::vector<glm::uvec3> f;
    unit_icosphere(p.subdivisions, v, f);
    GradientNoise noise(p.seed);
    // The displaced points in place of the unit ones.
    for (glm::dvec3 &u : v) {
        const double r =
            p.radius *
            (1.0 + p.amplitude * fbm(noise, u * p.frequency + glm::dvec3(17.3, 5.1, 9.7), p.octaves));
        u = p.center + r * u;
    }
    TriangleMesh m;
    m.positions.assign(v.begin(), v.end());
    m.normals = vertex_normals(v, f);
    m.triangles = std::move(f);
    return m;
}

namespace {
// Height above center.y and its x/z derivatives.
void heightfield_eval(const HeightfieldParams &p, double x, double z, double &h, double &hx, double &hz) {
    h = hx = hz = 0;
    for (const Wave &w : p.waves) {
        double k = 2.0 * kPi / w.wavelength, omega = std::sqrt(p.gravity * k);
        glm::dvec2 kd = k * w.direction;
        double arg = kd.x * x + kd.y * z - omega * p.time + w.phase;
        h += w.amplitude * std::sin(arg);
        double c = w.amplitude * std::cos(arg);
        hx += c * kd.x;
        hz += c * kd.y;
    }
}
}  // namespace

// Walls under the border and a bottom fan, with their own (flat-normal) vertices; the wall
// tops repeat the border positions exactly, so the welded mesh is closed.
template <class Id>
void close_heightfield(TriangleMesh &m, const HeightfieldParams &p, Id id) {
    std::vector<uint32_t> ring;  // border vertices in order around the grid
    for (int i = 0; i < p.nx; ++i) ring.push_back(id(i, 0));
    for (int j = 0; j < p.nz; ++j) ring.push_back(id(p.nx, j));
    for (int i = p.nx; i > 0; --i) ring.push_back(id(i, p.nz));
    for (int j = p.nz; j > 0; --j) ring.push_back(id(0, j));
    glm::dvec3 mid(p.center.x, p.bottom, p.center.z);
    auto add_triangle = [&](glm::dvec3 a, glm::dvec3 b, glm::dvec3 c, const glm::dvec3 &out) {
        glm::dvec3 n = glm::cross(b - a, c - a);
        if (glm::dot(n, out) < 0) std::swap(b, c);
        glm::vec3 fn(glm::normalize(out));
        uint32_t base = uint32_t(m.positions.size());
        for (const glm::dvec3 &q : {a, b, c}) {
            m.positions.push_back(glm::vec3(q));
            m.normals.push_back(fn);
        }
        m.triangles.push_back({base, base + 1, base + 2});
    };
    for (size_t k = 0; k < ring.size(); ++k) {
        glm::dvec3 t0(m.positions[ring[k]]), t1(m.positions[ring[(k + 1) % ring.size()]]);
        glm::dvec3 b0(t0.x, p.bottom, t0.z), b1(t1.x, p.bottom, t1.z);
        glm::dvec3 e = t1 - t0, out = glm::normalize(glm::dvec3(e.z, 0, -e.x));
        if (glm::dot(out, glm::dvec3(t0.x - p.center.x, 0, t0.z - p.center.z)) < 0) out = -out;
        add_triangle(t0, t1, b0, out);
        add_triangle(t1, b1, b0, out);
        add_triangle(b0, b1, mid, glm::dvec3(0, -1, 0));
    }
}

TriangleMesh make_heightfield(const HeightfieldParams &p) {
    TriangleMesh m;
    int nx = p.nx, nz = p.nz;
    m.positions.reserve(size_t(nx + 1) * size_t(nz + 1));
    for (int j = 0; j <= nz; ++j)
        for (int i = 0; i <= nx; ++i) {
            double x = p.center.x + p.size.x * (double(i) / nx - 0.5);
            double z = p.center.z + p.size.y * (double(j) / nz - 0.5);
            double h, hx, hz;
            heightfield_eval(p, x, z, h, hx, hz);
            m.positions.push_back(glm::vec3(x, p.center.y + h, z));
            m.normals.push_back(glm::vec3(glm::normalize(glm::dvec3(-hx, 1.0, -hz))));
        }
    auto id = [&](int i, int j) { return uint32_t(j * (nx + 1) + i); };
    m.triangles.reserve(size_t(nx) * size_t(nz) * 2);
    for (int j = 0; j < nz; ++j)
        for (int i = 0; i < nx; ++i) {
            // Wound so that (v1 - v0) x (v2 - v0) points up (+y).
            m.triangles.push_back({id(i, j), id(i, j + 1), id(i + 1, j)});
            m.triangles.push_back({id(i + 1, j), id(i, j + 1), id(i + 1, j + 1)});
        }
    if (p.closed) close_heightfield(m, p, id);
    return m;
}

double heightfield_min(const HeightfieldParams &p) {
    double s = 0;
    for (const Wave &w : p.waves) s += std::fabs(w.amplitude);
    return p.center.y - s;
}

std::vector<Wave> random_waves(int count, uint64_t seed, double lambda_min, double lambda_max,
                               const glm::dvec2 &wind, double spread_degrees, double rms_height) {
    Rng rng(seed, 0x77617665ull);
    std::vector<Wave> waves(size_t(std::max(count, 0)));
    double wind_angle = std::atan2(wind.y, wind.x), sum_sq = 0;
    for (Wave &w : waves) {
        w.wavelength = lambda_min * std::pow(lambda_max / lambda_min, rng.uniform());
        double a = wind_angle + (2.0 * rng.uniform() - 1.0) * spread_degrees * kPi / 180.0;
        w.direction = {std::cos(a), std::sin(a)};
        w.phase = 2.0 * kPi * rng.uniform();
        w.amplitude = w.wavelength;
        sum_sq += 0.5 * w.amplitude * w.amplitude;
    }
    double scale = sum_sq > 0 ? rms_height / std::sqrt(sum_sq) : 0;
    for (Wave &w : waves) w.amplitude *= scale;
    return waves;
}

}  // namespace vp
