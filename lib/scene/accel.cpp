#include "scene/accel.h"

#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#if __has_include(<embree4/rtcore.h>)
#include <embree4/rtcore.h>
#else
#include <embree3/rtcore.h>
#endif

#include "util/error.h"

namespace vp {

namespace {

struct SphereData {
    glm::dvec3 c;
    double r;
};

void sphere_bounds(const RTCBoundsFunctionArguments *args) {
    const SphereData &s = *static_cast<const SphereData *>(args->geometryUserPtr);
    // Pad by a few float ulps so the float box surely contains the double sphere.
    double pad = 1e-6 * (s.r + std::max({std::fabs(s.c.x), std::fabs(s.c.y), std::fabs(s.c.z)}));
    RTCBounds *b = args->bounds_o;
    b->lower_x = float(s.c.x - s.r - pad);
    b->lower_y = float(s.c.y - s.r - pad);
    b->lower_z = float(s.c.z - s.r - pad);
    b->upper_x = float(s.c.x + s.r + pad);
    b->upper_y = float(s.c.y + s.r + pad);
    b->upper_z = float(s.c.z + s.r + pad);
}

// Nearest root of |o + t d - c| = r with t in [tnear, tfar], in double precision.
bool sphere_hit(const SphereData &s, const glm::dvec3 &o, const glm::dvec3 &d, double tnear, double tfar,
                double &t) {
    glm::dvec3 oc = o - s.c;
    double a = glm::dot(d, d), b = glm::dot(oc, d);
    const double occ = glm::dot(oc, oc), c = occ - s.r * s.r;
    // This runs for every ray in scenes of few spheres (Accel::intersect tests them all, and
    // Embree would call a lone user geometry for every ray too), so most calls are misses
    // from outside: rejected here without the divisions below, and only where those surely
    // reject too. Moving away (b > 0): both roots are negative. A
    // line that misses by more than the rounding of |l|^2 below (a few ulps of |oc|^2):
    // the closest-approach test surely finds disc < 0.
    if (c > 0 && tnear >= 0 && (b > 0 || a * c - b * b > 1e-12 * a * occ)) return false;
    // Discriminant via the closest-approach vector (Ray Tracing Gems ch. 7): avoids the
    // cancellation of b^2 - a (|oc|^2 - r^2) for distant spheres.
    glm::dvec3 l = oc - (b / a) * d;
    double disc = a * (s.r * s.r - glm::dot(l, l));
    if (disc < 0) return false;
    double q = -(b + std::copysign(std::sqrt(disc), b));
    double t0 = q / a, t1 = c;
    t1 = q != 0 ? t1 / q : t0;
    if (t0 > t1) std::swap(t0, t1);
    if (t0 >= tnear && t0 <= tfar) {
        t = t0;
        return true;
    }
    if (t1 >= tnear && t1 <= tfar) {
        t = t1;
        return true;
    }
    return false;
}

void sphere_intersect(const RTCIntersectFunctionNArguments *args) {
    if (!args->valid[0]) return;
    const SphereData &s = *static_cast<const SphereData *>(args->geometryUserPtr);
    RTCRayHit *rh = reinterpret_cast<RTCRayHit *>(args->rayhit);  // N == 1: rtcIntersect1
    RTCRay &r = rh->ray;
    glm::dvec3 o(r.org_x, r.org_y, r.org_z), d(r.dir_x, r.dir_y, r.dir_z);
    double t;
    if (!sphere_hit(s, o, d, r.tnear, r.tfar, t)) return;
    glm::dvec3 n = o + t * d - s.c;
    r.tfar = float(t);
    rh->hit.Ng_x = float(n.x);
    rh->hit.Ng_y = float(n.y);
    rh->hit.Ng_z = float(n.z);
    rh->hit.u = rh->hit.v = 0;
    rh->hit.primID = args->primID;
    rh->hit.geomID = args->geomID;
    rh->hit.instID[0] = args->context->instID[0];
}

// A parallelogram p0 + a u + b v, (a, b) in [0, 1]^2: one quad of make_rectangle's layout
// (triangles {0, 1, 2} and {0, 2, 3}), as rectangles and boxes are built. du and dv are the
// dual vectors that read (a, b) off a point of its plane; n is the triangles' unit normal.
struct QuadData {
    glm::dvec3 p0, u, v, n, du, dv;
    double slack = 0;  // (a, b) may leave [0, 1] by this much: see mesh_quads
    unsigned shape = 0, first_prim = 0;
    // An axis-aligned quad (n, du and dv each with one non-zero coordinate: a floor, a
    // region's box) reads those coordinates only: the dot products' other terms are exact
    // zeros, so the hit is the same to the bit for a fraction of the work.
    int axis = -1, ua = 0, va = 0;
};

// The one non-zero coordinate of v, or -1.
int lone_axis(const glm::dvec3 &v) {
    const int nz = (v.x != 0) + (v.y != 0) + (v.z != 0);
    return nz != 1 ? -1 : v.x != 0 ? 0 : v.y != 0 ? 1 : 2;
}

// The quads of a mesh made of make_rectangle quads without vertex normals, or none.
std::vector<QuadData> mesh_quads(const TriangleMesh &m, unsigned shape) {
    if (!m.normals.empty() || m.triangles.empty() || m.triangles.size() % 2 ||
        m.positions.size() != 2 * m.triangles.size())
        return {};
    std::vector<QuadData> out;
    for (unsigned k = 0; 2 * k < m.triangles.size(); ++k) {
        const unsigned b = 4 * k;
        if (m.triangles[2 * k] != glm::uvec3(b, b + 1, b + 2) ||
            m.triangles[2 * k + 1] != glm::uvec3(b, b + 2, b + 3))
            return {};
        QuadData q;
        q.p0 = glm::dvec3(m.positions[b]);
        q.u = glm::dvec3(m.positions[b + 1]) - q.p0;
        q.v = glm::dvec3(m.positions[b + 3]) - q.p0;
        // A parallelogram only: its fourth corner where the other three put it.
        const glm::dvec3 off = glm::dvec3(m.positions[b + 2]) - (q.p0 + q.u + q.v);
        const double lu = glm::length(q.u), lv = glm::length(q.v);
        if (!(glm::length(off) <= 1e-6 * (lu + lv))) return {};
        const glm::dvec3 c = glm::cross(q.u, q.v);
        if (!(glm::length(c) > 0)) return {};
        q.n = c / glm::length(c);
        q.du = glm::cross(q.v, q.n) / glm::dot(q.u, glm::cross(q.v, q.n));
        q.dv = glm::cross(q.n, q.u) / glm::dot(q.v, glm::cross(q.n, q.u));
        // The corners are floats, each rounded on its own (the fourth one, which the
        // parallelogram does not use, by up to `off`): the edges two faces of a box share meet
        // only to that rounding. The slack, a few float ulps of the coordinates in units of the
        // shorter edge, closes every such seam, so that no ray slips between two faces (what
        // Embree's robust mode gives the triangles): they overlap by that much instead, and the
        // nearer hit wins.
        const double scale = std::max({std::fabs(q.p0.x), std::fabs(q.p0.y), std::fabs(q.p0.z)}) + lu + lv;
        q.slack = (16 * 0x1p-24 * scale + glm::length(off)) / std::min(lu, lv);
        q.axis = lone_axis(q.n);
        q.ua = lone_axis(q.du);
        q.va = lone_axis(q.dv);
        if (q.ua < 0 || q.va < 0 || glm::abs(q.n[std::max(q.axis, 0)]) != 1) q.axis = -1;
        q.shape = shape;
        q.first_prim = 2 * k;
        out.push_back(q);
    }
    return out;
}

// The quad's hit on o + t d with t in [0, tfar] (in double precision, as the spheres'), and
// which of its two triangles holds it.
inline bool quad_hit(const QuadData &q, const glm::dvec3 &o, const glm::dvec3 &d, double tfar, double &t,
                     int &tri) {
    const int w = q.axis;
    const double den = w >= 0 ? d[w] * q.n[w] : glm::dot(d, q.n);
    const double num = w >= 0 ? (q.p0[w] - o[w]) * q.n[w] : glm::dot(q.p0 - o, q.n);
    // Behind the origin (or parallel) without the division: most quads of a box are.
    if (!(num * den >= 0) || den == 0) return false;
    const double th = num / den;
    if (!(th <= tfar)) return false;
    double a, b;
    if (w >= 0) {
        a = ((o[q.ua] + th * d[q.ua]) - q.p0[q.ua]) * q.du[q.ua];
        b = ((o[q.va] + th * d[q.va]) - q.p0[q.va]) * q.dv[q.va];
    } else {
        const glm::dvec3 x = o + th * d - q.p0;
        a = glm::dot(x, q.du);
        b = glm::dot(x, q.dv);
    }
    const double lo = -q.slack, hi = 1 + q.slack;
    if (!(a >= lo && a <= hi && b >= lo && b <= hi)) return false;
    t = th;
    tri = b > a;  // {0, 1, 2} holds a >= b
    return true;
}

void embree_error(void *user, RTCError code, const char *msg) {
    std::string *out = static_cast<std::string *>(user);
    if (out->empty()) *out = strprintf("Embree error %d: %s", int(code), msg ? msg : "");
}

// Each coordinate rounded to float, as a double. The empty asm keeps the optimiser from
// folding the round trip: g++ 12.2 -O2 compiled double(float(x)) of a vectorised pair into x
// (docs/building.md §5.13; test Accel.LooseSpheresHitBitForBitWhatEmbreeSpheresHit).
double float_rounded(double x) {
    float f = float(x);
#if defined(__SSE2__)
    __asm__("" : "+x"(f));
#else
    volatile float v = f;
    f = v;
#endif
    return double(f);
}
glm::dvec3 float_rounded(const glm::dvec3 &v) {
    return {float_rounded(v.x), float_rounded(v.y), float_rounded(v.z)};
}

void init_ray(RTCRay &r, const Ray &ray, double tmax) {
    r.org_x = float(ray.o.x);
    r.org_y = float(ray.o.y);
    r.org_z = float(ray.o.z);
    r.dir_x = float(ray.d.x);
    r.dir_y = float(ray.d.y);
    r.dir_z = float(ray.d.z);
    r.tnear = 0.f;
    r.tfar = tmax >= double(INFINITY) ? INFINITY : float(tmax);
    r.time = 0.f;
    r.mask = 0xffffffffu;
    r.id = 0;
    r.flags = 0;
}

}  // namespace

void set_flush_denormals() {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

glm::dvec3 SurfaceHit::spawn(const glm::dvec3 &dir) const {
    double scale = 1.0 + std::max({std::fabs(p.x), std::fabs(p.y), std::fabs(p.z)});
    double eps = 2e-5 * scale;
    return p + (glm::dot(dir, ng) >= 0 ? eps : -eps) * ng;
}

// Scenes with at most this many spheres test them after Embree's query instead of inside
// it: Embree calls a user geometry's function for every ray anyway (a BVH of a few leaves
// culls nothing), so this saves only its dispatch and second BVH (examples/smoke, one ball:
// photon-shoot 6% less CPU). More spheres go to Embree's BVH, which culls them.
constexpr size_t kMaxLooseSpheres = 4;
// The same for quads (a rectangle is one, a box six): below this many, testing them all in
// double precision costs less than Embree's query (examples/smoke, a ball, a floor and the
// region's box: photon-shoot 15% less CPU, 9.3 queries a photon; docs/method.md §20).
constexpr size_t kMaxLooseQuads = 8;

struct Accel::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    std::vector<SphereData> spheres;  // one per shape (unused for meshes); stable storage
    std::vector<unsigned> loose;      // the spheres tested after Embree's query, by shape index
    std::vector<QuadData> quads;      // the rectangles' and boxes' quads tested after it
    bool embree_empty = true;         // no geometry in Embree: its query is skipped
    std::string error;
};

Accel::Accel(const Scene &scene) : scene_(scene), impl_(std::make_unique<Impl>()) {
    Impl &m = *impl_;
    m.device = rtcNewDevice(nullptr);
    if (!m.device) fail("cannot create an Embree device (error %d)", int(rtcGetDeviceError(nullptr)));
    rtcSetDeviceErrorFunction(m.device, embree_error, &m.error);
    m.scene = rtcNewScene(m.device);
    // Robust mode: watertight triangle edges, so rays cannot slip between the triangles of a
    // closed mesh and lose track of the medium they are in.
    rtcSetSceneFlags(m.scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(m.scene, RTC_BUILD_QUALITY_HIGH);
    m.spheres.resize(scene.shapes.size());
    size_t nspheres = 0;
    for (const Shape &s : scene.shapes) nspheres += s.is_sphere();
    // Rectangles and boxes (the default medium's region among them) go loose too while their
    // quads are few, so that a scene of a ball, a floor and a region asks Embree nothing.
    std::vector<std::vector<QuadData>> quads(scene.shapes.size());
    size_t nquads = 0;
    for (size_t i = 0; i < scene.shapes.size(); ++i)
        if (!scene.shapes[i].is_sphere()) {
            quads[i] = mesh_quads(scene.shapes[i].mesh, unsigned(i));
            nquads += quads[i].size();
        }
    for (size_t i = 0; i < scene.shapes.size(); ++i) {
        const Shape &s = scene.shapes[i];
        RTCGeometry g;
        if (s.is_sphere() && nspheres <= kMaxLooseSpheres) {
            m.spheres[i] = {s.center, s.radius};
            m.loose.push_back(unsigned(i));
            continue;
        }
        if (!quads[i].empty() && nquads <= kMaxLooseQuads) {
            m.quads.insert(m.quads.end(), quads[i].begin(), quads[i].end());
            continue;
        }
        m.embree_empty = false;
        if (s.is_sphere()) {
            m.spheres[i] = {s.center, s.radius};
            g = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_USER);
            rtcSetGeometryUserPrimitiveCount(g, 1);
            rtcSetGeometryUserData(g, &m.spheres[i]);
            rtcSetGeometryBoundsFunction(g, sphere_bounds, nullptr);
            rtcSetGeometryIntersectFunction(g, sphere_intersect);
        } else {
            g = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
            float *v = static_cast<float *>(rtcSetNewGeometryBuffer(
                g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), s.mesh.positions.size()));
            unsigned *ix = static_cast<unsigned *>(
                rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                        s.mesh.triangles.size()));
            if (!v || !ix) fail("Embree: cannot allocate the buffers of shape '%s'", s.name.c_str());
            for (size_t k = 0; k < s.mesh.positions.size(); ++k)
                for (int c = 0; c < 3; ++c) v[3 * k + size_t(c)] = s.mesh.positions[k][c];
            for (size_t k = 0; k < s.mesh.triangles.size(); ++k)
                for (int c = 0; c < 3; ++c) ix[3 * k + size_t(c)] = s.mesh.triangles[k][c];
        }
        rtcCommitGeometry(g);
        rtcAttachGeometryByID(m.scene, g, unsigned(i));
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(m.scene);
    if (!m.error.empty()) fail("%s", m.error.c_str());
}

Accel::~Accel() {
    if (impl_->scene) rtcReleaseScene(impl_->scene);
    if (impl_->device) rtcReleaseDevice(impl_->device);
}

bool Accel::intersect(const Ray &ray, SurfaceHit &hit, double tmax) const {
    const Impl &m = *impl_;
    RTCRayHit rh;
    init_ray(rh.ray, ray, tmax);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    if (!m.embree_empty) {
#if RTC_VERSION_MAJOR >= 4
        rtcIntersect1(m.scene, &rh, nullptr);
#else
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        rtcIntersect1(m.scene, &ctx, &rh);
#endif
    }
    if (!m.loose.empty()) {
        // What sphere_intersect would do inside Embree: the float ray, Embree's t range. The
        // float ray is rounded again in registers: reading it back from rh.ray loads two
        // floats just stored one by one as an 8-byte word, which stalls the store forwarding
        // (16% of this function in the smoke's shooting).
        RTCRay &r = rh.ray;
        const glm::dvec3 o = float_rounded(ray.o), d = float_rounded(ray.d);
        for (unsigned i : m.loose) {
            double t;
            if (!sphere_hit(m.spheres[i], o, d, r.tnear, r.tfar, t)) continue;
            r.tfar = float(t);
            rh.hit.geomID = i;
            rh.hit.primID = 0;
        }
    }
    bool found = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    double t_hit = found ? double(rh.ray.tfar) : tmax;
    const QuadData *quad = nullptr;
    for (const QuadData &q : m.quads) {
        double t;
        int tri;
        if (!quad_hit(q, ray.o, ray.d, t_hit, t, tri)) continue;
        // A surface lying on a medium's boundary (a floor on the region's face, a light under
        // a ceiling) wins the tie: the ray meets it, in the medium it travels through, and
        // does not cross into the next just in front of it.
        if (found && t == t_hit &&
            (scene_.shapes[q.shape].transition || !scene_.shapes[rh.hit.geomID].transition))
            continue;
        if (!found && t == tmax) continue;  // (0, tmax): open at the far end
        t_hit = t;
        found = true;
        quad = &q;
        rh.hit.geomID = q.shape;
        rh.hit.primID = q.first_prim + unsigned(tri);
    }
    if (!found) return false;
    const Shape &s = scene_.shapes[rh.hit.geomID];
    hit.shape = int(rh.hit.geomID);
    hit.prim = int(rh.hit.primID);
    hit.t = t_hit;
    hit.p = ray.o + hit.t * ray.d;
    if (quad) {
        hit.ng = hit.ns = quad->n;                               // its triangles' normal
        hit.p -= glm::dot(hit.p - quad->p0, quad->n) * quad->n;  // onto its plane
    } else if (s.is_sphere()) {
        glm::dvec3 n = glm::normalize(hit.p - s.center);
        hit.ng = hit.ns = n;
        hit.p = s.center + s.radius * n;
    } else {
        const glm::uvec3 &tri = s.mesh.triangles[rh.hit.primID];
        glm::dvec3 v0(s.mesh.positions[tri[0]]), v1(s.mesh.positions[tri[1]]), v2(s.mesh.positions[tri[2]]);
        glm::dvec3 n = glm::cross(v1 - v0, v2 - v0);
        double len = glm::length(n);
        hit.ng = len > 0 ? n / len : glm::dvec3(-ray.d);
        // Back onto the triangle's plane: removes the float error of t along the ray.
        hit.p -= glm::dot(hit.p - v0, hit.ng) * hit.ng;
        hit.ns = hit.ng;
        if (!s.mesh.normals.empty()) {
            double u = rh.hit.u, v = rh.hit.v;
            glm::dvec3 sn = (1.0 - u - v) * glm::dvec3(s.mesh.normals[tri[0]]) +
                            u * glm::dvec3(s.mesh.normals[tri[1]]) + v * glm::dvec3(s.mesh.normals[tri[2]]);
            double sl = glm::length(sn);
            if (sl > 0) {
                sn /= sl;
                // Keep the shading normal on the geometric normal's side.
                hit.ns = glm::dot(sn, hit.ng) > 0 ? sn : hit.ng;
            }
        }
    }
    hit.front = glm::dot(ray.d, hit.ng) < 0;
    hit.material = s.material;
    hit.light = s.light;
    hit.transition = s.transition;
    hit.interior = s.interior;
    hit.exterior = s.exterior;
    return true;
}

int Accel::medium_at(const glm::dvec3 &p) const {
    // Nearly vertical: heightfields (inside = below) are then crossed from below or above.
    const glm::dvec3 dir = glm::normalize(glm::dvec3(0.0123, 1.0, 0.0171));
    Ray ray{p, dir};
    for (int i = 0; i < 10000; ++i) {
        SurfaceHit h;
        if (!intersect(ray, h)) break;
        if (h.transition) return h.front ? h.exterior : h.interior;
        // A surface lying on a face of the default medium's region (a rectangle light on its
        // top) wins the tie with the face (intersect), and the walk would step past both: the
        // face is crossed there all the same, outward where the ray leaves the box.
        if (const int side = region_face_side(h.p, dir)) return side > 0 ? scene_.default_medium : kVacuum;
        ray.o = h.spawn(dir);
    }
    return scene_.default_region ? kVacuum : scene_.default_medium;
}

// +1 where p lies on a face of the default medium's region and dir leaves the box through it,
// -1 where dir enters it there, 0 off its faces (or without a region).
int Accel::region_face_side(const glm::dvec3 &p, const glm::dvec3 &dir) const {
    if (!scene_.default_region) return 0;
    const glm::dvec3 &lo = scene_.region_lo, &hi = scene_.region_hi;
    for (int a = 0; a < 3; ++a) {
        const double tol = 1e-9 * (1 + std::max(std::fabs(lo[a]), std::fabs(hi[a])));
        bool within = true;
        for (int b = 0; b < 3; ++b)
            if (b != a) within = within && p[b] >= lo[b] - tol && p[b] <= hi[b] + tol;
        if (!within) continue;
        if (std::fabs(p[a] - hi[a]) <= tol) return dir[a] > 0 ? 1 : -1;
        if (std::fabs(p[a] - lo[a]) <= tol) return dir[a] < 0 ? 1 : -1;
    }
    return 0;
}

}  // namespace vp
