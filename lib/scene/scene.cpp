#include "scene/scene.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdlib>
#include <map>
#include <optional>
#include <set>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "util/error.h"
#include "util/log.h"
#include "scene/mesh_io.h"
#include "io/vdb_grid.h"
#include "io/crc32.h"
#include "io/metadata.h"
#include "util/sampling.h"
#include "io/stream.h"

namespace vp {

using json = nlohmann::json;

const Camera &Scene::require_camera() const {
    if (!camera) fail("%s: the scene has no camera", path.empty() ? "(scene)" : path.c_str());
    return *camera;
}

bool Scene::bounds(glm::dvec3 &lo, glm::dvec3 &hi) const {
    bool any = false;
    auto grow = [&](const glm::dvec3 &a, const glm::dvec3 &b) {
        lo = any ? glm::min(lo, a) : a;
        hi = any ? glm::max(hi, b) : b;
        any = true;
    };
    for (const Shape &s : shapes) {
        glm::dvec3 a, b;
        if (s.is_sphere())
            grow(s.center - glm::dvec3(s.radius), s.center + glm::dvec3(s.radius));
        else if (s.mesh.bounds(a, b))
            grow(a, b);
    }
    return any;
}

bool Scene::anisotropic() const {
    for (const Medium &m : media)
        if (!m.isotropic()) return true;
    return false;
}

bool Scene::has_scattering_medium() const {
    auto scatters = [&](int m) {
        if (m < 0) return false;
        if (media[size_t(m)].empty()) return false;
        const Rgb &s = media[size_t(m)].sigma_s;
        return s.x > 0 || s.y > 0 || s.z > 0;
    };
    if (scatters(default_medium)) return true;
    for (const Shape &s : shapes)
        if (s.transition && (scatters(s.interior) || scatters(s.exterior))) return true;
    return false;
}

int Scene::find_medium(const std::string &name) const {
    for (size_t i = 0; i < media.size(); ++i)
        if (media[i].name == name) return int(i);
    return -1;
}

int Scene::find_material(const std::string &name) const {
    for (size_t i = 0; i < materials.size(); ++i)
        if (materials[i].name == name) return int(i);
    return -1;
}

std::string Scene::medium_name(int m) const {
    if (m == kVacuum) return "vacuum";
    return m >= 0 && size_t(m) < media.size() ? media[size_t(m)].name : "?";
}

namespace {

// ---- parsing context and JSON access with error locations --------------------------------

struct Ctx {
    std::string file;      // for messages
    std::string base_dir;  // mesh paths are relative to this
    double frame = 0;
};

std::string pointer_token(const std::string &key) {
    std::string out;
    for (char c : key) {
        if (c == '~')
            out += "~0";
        else if (c == '/')
            out += "~1";
        else
            out += c;
    }
    return out;
}

const char *json_type(const json &j) {
    if (j.is_null()) return "null";
    if (j.is_boolean()) return "a boolean";
    if (j.is_number()) return "a number";
    if (j.is_string()) return "a string";
    if (j.is_array()) return "an array";
    return "an object";
}

std::string fmt_num(double v) { return strprintf("%g", v); }

// The shortest decimal that reads back as v: 1e9 + 1e-6 must not print as 1e+09 beside the
// limit 1e+09 it exceeds.
std::string shortest_num(double v) {
    for (int digits = 6; digits < 17; ++digits) {
        std::string s = strprintf("%.*g", digits, v);
        if (std::strtod(s.c_str(), nullptr) == v) return s;
    }
    return strprintf("%.17g", v);
}

bool all_finite(double v) { return std::isfinite(v); }
template <int N>
bool all_finite(const glm::vec<N, double> &v) {
    for (int i = 0; i < N; ++i)
        if (!std::isfinite(v[i])) return false;
    return true;
}

// A JSON value with its location. Values that may be keyframed go through number()/vec3().
struct Node {
    const Ctx *ctx;
    const json *j;
    std::string ptr;

    [[noreturn]] void error(const char *fmt, ...) const __attribute__((format(printf, 2, 3))) {
        va_list ap;
        va_start(ap, fmt);
        std::string msg = vstrprintf(fmt, ap);
        va_end(ap);
        throw Error(ctx->file + ": " + (ptr.empty() ? "/" : ptr) + ": " + msg);
    }
    Node at(size_t i) const { return {ctx, &(*j)[i], ptr + "/" + std::to_string(i)}; }

    double plain_number() const {
        if (!j->is_number()) error("expected a number, got %s", json_type(*j));
        double v = j->get<double>();
        if (!std::isfinite(v)) error("must be finite");
        return v;
    }
    bool is_keyframed() const { return j->is_object() && j->contains("keyframes"); }

    // Linear interpolation between keyframes {"keyframes": [{"frame": F, "value": V}, ...]},
    // held constant before the first and after the last.
    template <class T, class Read>
    T animated(Read read) const {
        if (!is_keyframed()) return read(*this);
        for (auto it = j->begin(); it != j->end(); ++it)
            if (it.key() != "keyframes" && it.key() != "comment")
                error("unknown key \"%s\" in a keyframed value (known: keyframes, comment)",
                      it.key().c_str());
        Node keys{ctx, &(*j)["keyframes"], ptr + "/keyframes"};
        if (!keys.j->is_array() || keys.j->empty())
            keys.error("expected a non-empty array of {frame, value}");
        std::vector<double> frames;
        std::vector<T> values;
        for (size_t i = 0; i < keys.j->size(); ++i) {
            Node k = keys.at(i);
            if (!k.j->is_object()) k.error("expected an object {\"frame\": F, \"value\": V}");
            for (auto it = k.j->begin(); it != k.j->end(); ++it)
                if (it.key() != "frame" && it.key() != "value" && it.key() != "comment")
                    k.error("unknown key \"%s\" (known: frame, value, comment)", it.key().c_str());
            if (!k.j->contains("frame") || !k.j->contains("value"))
                k.error("a keyframe needs \"frame\" and \"value\"");
            Node f{ctx, &(*k.j)["frame"], k.ptr + "/frame"};
            double fr = f.plain_number();
            if (!frames.empty() && !(fr > frames.back())) f.error("keyframes must have increasing frames");
            frames.push_back(fr);
            values.push_back(read(Node{ctx, &(*k.j)["value"], k.ptr + "/value"}));
        }
        double t = ctx->frame;
        if (t <= frames.front()) return values.front();
        if (t >= frames.back()) return values.back();
        size_t i = size_t(std::upper_bound(frames.begin(), frames.end(), t) - frames.begin());
        double a = (t - frames[i - 1]) / (frames[i] - frames[i - 1]);
        // Not v0 + (v1 - v0) a: the difference of keyframes -1e308 and 1e308 overflows.
        T v = values[i - 1] * (1.0 - a) + values[i] * a;
        if (!all_finite(v)) error("the value interpolated at frame %s is not finite", fmt_num(t).c_str());
        return v;
    }

    double number() const {
        return animated<double>([](const Node &n) { return n.plain_number(); });
    }
    glm::dvec3 vec3() const {
        return animated<glm::dvec3>([](const Node &n) {
            if (!n.j->is_array() || n.j->size() != 3)
                n.error("expected an array of 3 numbers, got %s", json_type(*n.j));
            return glm::dvec3(n.at(0).plain_number(), n.at(1).plain_number(), n.at(2).plain_number());
        });
    }
    glm::dvec2 vec2() const {
        return animated<glm::dvec2>([](const Node &n) {
            if (!n.j->is_array() || n.j->size() != 2)
                n.error("expected an array of 2 numbers, got %s", json_type(*n.j));
            return glm::dvec2(n.at(0).plain_number(), n.at(1).plain_number());
        });
    }
    // An RGB triple, or one number for grey.
    Rgb rgb() const {
        return animated<Rgb>([](const Node &n) {
            if (n.j->is_number()) return Rgb(n.plain_number());
            if (!n.j->is_array() || n.j->size() != 3)
                n.error("expected a number or an array of 3 numbers (RGB), got %s", json_type(*n.j));
            return Rgb(n.at(0).plain_number(), n.at(1).plain_number(), n.at(2).plain_number());
        });
    }
    std::string string() const {
        if (!j->is_string()) error("expected a string, got %s", json_type(*j));
        return j->get<std::string>();
    }
    long long integer(long long lo, long long hi) const {
        if (!j->is_number_integer())
            error("expected an integer, got %s", j->is_number() ? "a fraction" : json_type(*j));
        long long v = j->get<long long>();
        if (j->is_number_unsigned() && j->get<unsigned long long>() > (unsigned long long)hi) v = hi + 1;
        if (v < lo || v > hi) error("must lie in [%lld, %lld] (got %s)", lo, hi, j->dump().c_str());
        return v;
    }
};

// A JSON object whose keys are consumed as they are read; finish() rejects the rest.
class Obj {
public:
    Obj(const Node &n, std::string what) : n_(n), what_(std::move(what)) {
        if (!n.j->is_object()) n.error("expected an object (%s), got %s", what_.c_str(), json_type(*n.j));
        known_.push_back("comment");
    }
    const Node &node() const { return n_; }
    bool has(const char *key) {
        note(key);
        return n_.j->contains(key);
    }
    Node get(const char *key) {
        note(key);
        auto it = n_.j->find(key);
        if (it == n_.j->end()) n_.error("missing key \"%s\" (%s)", key, what_.c_str());
        return {n_.ctx, &*it, n_.ptr + "/" + pointer_token(key)};
    }
    double number(const char *key, std::optional<double> def = std::nullopt) {
        if (def && !has(key)) return *def;
        return get(key).number();
    }
    // Number with a range check: lo <= v (or lo < v when open_lo), v <= hi.
    double number_in(const char *key, std::optional<double> def, double lo, double hi, bool open_lo = false) {
        if (def && !has(key)) return *def;
        Node n = get(key);
        double v = n.number();
        if (open_lo ? !(v > lo) : !(v >= lo))
            n.error("must be %s %s (got %s)", open_lo ? ">" : ">=", fmt_num(lo).c_str(), fmt_num(v).c_str());
        if (!(v <= hi)) n.error("must be <= %s (got %s)", fmt_num(hi).c_str(), fmt_num(v).c_str());
        return v;
    }
    glm::dvec3 vec3(const char *key, std::optional<glm::dvec3> def = std::nullopt) {
        if (def && !has(key)) return *def;
        return get(key).vec3();
    }
    // A direction: any non-zero vector, returned normalised.
    glm::dvec3 direction(const char *key, std::optional<glm::dvec3> def = std::nullopt) {
        if (def && !has(key)) return *def;
        Node n = get(key);
        glm::dvec3 v = n.vec3();
        double len = glm::length(v);
        if (!(len > 0)) n.error("must be a non-zero vector");
        return v / len;
    }
    Rgb rgb_in(const char *key, std::optional<Rgb> def, double lo, double hi) {
        if (def && !has(key)) return *def;
        Node n = get(key);
        Rgb v = n.rgb();
        for (int c = 0; c < 3; ++c)
            if (!(v[c] >= lo && v[c] <= hi))
                n.error("every channel must lie in [%s, %s] (got %s)", fmt_num(lo).c_str(),
                        hi == HUGE_VAL ? "inf" : fmt_num(hi).c_str(), fmt_num(v[c]).c_str());
        return v;
    }
    std::string string(const char *key, std::optional<std::string> def = std::nullopt) {
        if (def && !has(key)) return *def;
        return get(key).string();
    }
    long long integer(const char *key, long long def, long long lo, long long hi) {
        if (!has(key)) return def;
        return get(key).integer(lo, hi);
    }
    void finish() const {
        for (auto it = n_.j->begin(); it != n_.j->end(); ++it)
            if (std::find(known_.begin(), known_.end(), it.key()) == known_.end()) {
                std::string list;
                for (const auto &k : known_) list += (list.empty() ? "" : ", ") + k;
                n_.error("unknown key \"%s\" for %s (known: %s)", it.key().c_str(), what_.c_str(),
                         list.c_str());
            }
    }

private:
    void note(const char *key) {
        if (std::find(known_.begin(), known_.end(), key) == known_.end()) known_.push_back(key);
    }
    Node n_;
    std::string what_;
    std::vector<std::string> known_;
};

// ---- numeric limits (scene.h, formats/scene.md) -------------------------------------------
// Checked on the values the tools will use (after transforms and keyframes), so that nothing
// reaches Embree's float arithmetic or the estimators where it would overflow.

void check_extent(const Node &n, const char *what, const glm::dvec3 &lo, const glm::dvec3 &hi) {
    for (int a = 0; a < 3; ++a)
        for (double v : {lo[a], hi[a]})
            if (!(std::fabs(v) <= kMaxSceneCoordinate))
                n.error("%s%s%c = %s%s the limit of scene coordinates (|%c| <= %s)", what,
                        *what ? " reaches " : "", "xyz"[a], shortest_num(v).c_str(),
                        *what ? ", beyond" : " is beyond", "xyz"[a], fmt_num(kMaxSceneCoordinate).c_str());
}

void check_shape_extent(const Node &n, const Shape &s) {
    if (s.is_sphere()) {
        check_extent(n, "the sphere", s.center - glm::dvec3(s.radius), s.center + glm::dvec3(s.radius));
        return;
    }
    for (const glm::vec3 &p : s.mesh.positions) check_extent(n, "the shape", glm::dvec3(p), glm::dvec3(p));
}

void check_light_limits(const Node &n, const Light &l) {
    glm::dvec3 r(0.0);
    if (l.type == LightType::Sphere || l.type == LightType::Directional) r = glm::dvec3(l.radius);
    if (l.type == LightType::Rectangle) r = 0.5 * (glm::abs(l.edge_u) + glm::abs(l.edge_v));
    check_extent(n, "the light", l.position - r, l.position + r);
    if (!l.is_area()) return;
    Rgb radiance = l.radiance();
    if (!(l.area() > 0) || !(std::max({radiance.x, radiance.y, radiance.z}) <= kMaxLightRadiance))
        n.error("the light's radiance, power / (pi area) = %s, exceeds %s: make it larger or less powerful",
                fmt_num(std::max({radiance.x, radiance.y, radiance.z})).c_str(),
                fmt_num(kMaxLightRadiance).c_str());
}

// A separate pass over the parsed media, which keeps parse_media as it is.
void check_medium_limits(const Scene &scene, Obj &root) {
    if (!root.has("media")) return;
    Node media = root.get("media");
    for (const Medium &m : scene.media)
        for (const char *key : {"sigma_s", "sigma_a"}) {
            const Rgb &v = key[6] == 's' ? m.sigma_s : m.sigma_a;
            double top = std::max({v.x, v.y, v.z});
            if (!(top <= kMaxMediumCoefficient))
                Node{media.ctx, &media.j->at(m.name).at(key),
                     media.ptr + "/" + pointer_token(m.name) + "/" + key}
                    .error("every channel must lie in [0, %s] (got %s)",
                           fmt_num(kMaxMediumCoefficient).c_str(), fmt_num(top).c_str());
        }
}

// ---- transforms ---------------------------------------------------------------------------

struct Xform {
    glm::dmat4 m{1.0};
    glm::dvec3 point(const glm::dvec3 &p) const { return glm::dvec3(m * glm::dvec4(p, 1.0)); }
    glm::dvec3 vector(const glm::dvec3 &v) const { return glm::dmat3(m) * v; }
    glm::dvec3 normal(const glm::dvec3 &n) const {
        return glm::normalize(glm::transpose(glm::inverse(glm::dmat3(m))) * n);
    }
    // The uniform scale factor, or < 0 if the linear part is not a similarity.
    double uniform_scale() const {
        glm::dmat3 a(m);
        glm::dmat3 g = glm::transpose(a) * a;
        double s2 = (g[0][0] + g[1][1] + g[2][2]) / 3.0;
        for (int i = 0; i < 3; ++i)
            for (int k = 0; k < 3; ++k)
                if (std::fabs(g[i][k] - (i == k ? s2 : 0.0)) > 1e-9 * std::max(1.0, s2)) return -1;
        return std::sqrt(s2);
    }
    bool identity() const { return m == glm::dmat4(1.0); }
};

// {"translate": v, "rotate": {"axis": v, "angle": degrees}, "scale": s|v} as T * R * S,
// or {"matrix": [16 numbers, row-major]}.
Xform parse_transform(Obj &parent) {
    Xform x;
    if (!parent.has("transform")) return x;
    Obj o(parent.get("transform"), "a transform");
    if (o.has("matrix")) {
        Node n = o.get("matrix");
        if (!n.j->is_array() || n.j->size() != 16) n.error("expected 16 numbers (a row-major 4x4 matrix)");
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) x.m[c][r] = n.at(size_t(4 * r + c)).number();
        if (x.m[0][3] != 0 || x.m[1][3] != 0 || x.m[2][3] != 0 || x.m[3][3] != 1)
            n.error("the last row must be 0 0 0 1 (affine transforms only)");
        if (o.has("translate") || o.has("rotate") || o.has("scale"))
            o.node().error("\"matrix\" cannot be combined with translate, rotate or scale");
    } else {
        glm::dvec3 t = o.vec3("translate", glm::dvec3(0.0));
        glm::dvec3 s(1.0);
        if (o.has("scale")) {
            Node n = o.get("scale");
            s = n.rgb();  // a number or 3 numbers
            if (!(s.x > 0 && s.y > 0 && s.z > 0)) n.error("scale factors must be > 0");
        }
        glm::dmat4 r(1.0);
        if (o.has("rotate")) {
            Obj ro(o.get("rotate"), "a rotation");
            glm::dvec3 axis = ro.direction("axis");
            double angle = ro.number("angle");
            ro.finish();
            r = glm::rotate(glm::dmat4(1.0), glm::radians(angle), axis);
        }
        x.m = glm::translate(glm::dmat4(1.0), t) * r * glm::scale(glm::dmat4(1.0), s);
    }
    o.finish();
    if (std::fabs(glm::determinant(glm::dmat3(x.m))) < 1e-12)
        parent.get("transform").error("the transform is singular");
    return x;
}

void transform_mesh(TriangleMesh &m, const Xform &x) {
    if (x.identity()) return;
    for (auto &p : m.positions) p = glm::vec3(x.point(glm::dvec3(p)));
    for (auto &n : m.normals) n = glm::vec3(x.normal(glm::dvec3(n)));
    if (glm::determinant(glm::dmat3(x.m)) < 0)  // mirroring flips the winding: restore "out"
        for (auto &t : m.triangles) std::swap(t[1], t[2]);
}

// ---- sections -----------------------------------------------------------------------------

void parse_camera(Scene &scene, Obj &root) {
    if (!root.has("camera")) return;
    Node n = root.get("camera");
    Obj o(n, "the camera");
    glm::dvec3 pos = o.vec3("position"), at = o.vec3("look_at"), up = o.vec3("up", glm::dvec3(0, 1, 0));
    double fov = o.number_in("fov", std::nullopt, 0, 180, true);
    Node res = o.get("resolution");
    if (!res.j->is_array() || res.j->size() != 2) res.error("expected [width, height]");
    int w = int(res.at(0).integer(1, 1 << 16)), h = int(res.at(1).integer(1, 1 << 16));
    o.finish();
    check_extent(o.get("position"), "", pos, pos);
    check_extent(o.get("look_at"), "", at, at);
    try {
        scene.camera = Camera(pos, at, up, fov, w, h);
    } catch (const Error &e) {
        n.error("%s", e.what());
    }
}

// "isotropic", {"type": "isotropic"} or {"type": "hg", "g": g}; returns the HG asymmetry
// (0 for isotropic). g = +-1 is refused: a delta phase function has no density to evaluate.
double parse_phase(const Node &n) {
    if (n.j->is_string()) {
        if (n.string() != "isotropic")
            n.error(
                "unknown phase function \"%s\" (known: isotropic, or an object {\"type\": \"hg\", "
                "\"g\": g})",
                n.string().c_str());
        return 0.0;
    }
    Obj o(n, "a phase function");
    const std::string type = o.string("type");
    double g = 0;
    if (type == "hg") {
        Node gn = o.get("g");
        g = gn.number();
        if (!(g > -1 && g < 1)) gn.error("must lie in (-1, 1) (got %s)", fmt_num(g).c_str());
    } else if (type != "isotropic") {
        o.get("type").error("unknown phase function type \"%s\" (known: isotropic, hg)", type.c_str());
    }
    o.finish();
    return g;
}

std::string join_path(const std::string &dir, const std::string &file);

// {"type": "grid", "file": f, "grid": name (default "density"), "transform": ...}: the density
// of a float grid of an OpenVDB file scales sigma_s and sigma_a.
void parse_grid(Obj &o, Medium &m) {
    Node f = o.get("file");
    const std::string file = join_path(f.ctx->base_dir, f.string());
    const std::string name = o.string("grid", "density");
    if (name.empty()) o.get("grid").error("must name a grid");
    const Xform x = parse_transform(o);
    const int piece_cells = int(o.has("piece_cells") ? o.get("piece_cells").integer(1, DensityGrid::kBlock)
                                                     : DensityGrid::kDefaultPieceCells);
    if (DensityGrid::kBlock % piece_cells != 0)
        o.get("piece_cells").error("must divide %d: 1, 2, 4 or 8 (got %d)", DensityGrid::kBlock, piece_cells);
    try {
        auto g =
            std::make_shared<DensityGrid>(read_vdb_grid(file, name), x.m, file + ": grid \"" + name + "\"");
        g->set_piece_cells(piece_cells);
        m.grid = g;
    } catch (const Error &e) {
        f.error("%s", e.what());
    }
    if (!m.grid->empty()) {
        glm::dvec3 lo, hi;
        m.grid->bounds(lo, hi);
        check_extent(f, "the grid", lo, hi);
    }
}

void parse_media(Scene &scene, Obj &root) {
    if (!root.has("media")) return;
    Node n = root.get("media");
    if (!n.j->is_object()) n.error("expected an object mapping names to media");
    for (auto it = n.j->begin(); it != n.j->end(); ++it) {
        if (it.key() == "comment") continue;
        Node mn{n.ctx, &it.value(), n.ptr + "/" + pointer_token(it.key())};
        if (it.key() == "vacuum" || it.key().empty())
            mn.error("\"%s\" cannot name a medium", it.key().c_str());
        Obj o(mn, "a medium");
        Medium m;
        m.name = it.key();
        const std::string type = o.has("type") ? o.string("type") : "homogeneous";
        if (type != "homogeneous" && type != "grid")
            o.get("type").error("unknown medium type \"%s\" (known: homogeneous, grid)", type.c_str());
        m.sigma_s = o.rgb_in("sigma_s", std::nullopt, 0, HUGE_VAL);
        m.sigma_a = o.rgb_in("sigma_a", std::nullopt, 0, HUGE_VAL);
        if (o.has("phase")) m.g = parse_phase(o.get("phase"));
        if (type == "grid") parse_grid(o, m);
        o.finish();
        scene.media.push_back(m);
    }
}

Material parse_material(Obj &o, const std::string &name) {
    Material m;
    m.name = name;
    std::string type = o.string("type");
    if (type == "diffuse") {
        m.type = MaterialType::Diffuse;
        m.albedo = o.rgb_in("albedo", Rgb(0.8), 0, 1);
    } else if (type == "mirror") {
        m.type = MaterialType::Mirror;
        m.tint = o.rgb_in("tint", Rgb(1.0), 0, 1);
    } else if (type == "dielectric") {
        m.type = MaterialType::Dielectric;
        m.ior = o.number_in("ior", 1.5, 0, 10, true);
        m.exterior_ior = o.number_in("exterior_ior", 1.0, 0, 10, true);
        m.tint = o.rgb_in("tint", Rgb(1.0), 0, 1);
    } else if (type == "absorber") {
        m.type = MaterialType::Absorber;
    } else if (type == "interface") {
        m.type = MaterialType::Interface;
    } else {
        o.get("type").error(
            "unknown material type \"%s\" (known: diffuse, mirror, dielectric, absorber, interface)",
            type.c_str());
    }
    o.finish();
    return m;
}

void parse_materials(Scene &scene, Obj &root) {
    if (!root.has("materials")) return;
    Node n = root.get("materials");
    if (!n.j->is_object()) n.error("expected an object mapping names to materials");
    for (auto it = n.j->begin(); it != n.j->end(); ++it) {
        if (it.key() == "comment") continue;
        Node mn{n.ctx, &it.value(), n.ptr + "/" + pointer_token(it.key())};
        if (it.key().empty()) mn.error("a material name cannot be empty");
        Obj o(mn, "a material");
        scene.materials.push_back(parse_material(o, it.key()));
    }
}

int medium_ref(const Scene &scene, const Node &n) {
    std::string name = n.string();
    if (name == "vacuum") return kVacuum;
    int m = scene.find_medium(name);
    if (m < 0) {
        std::string list;
        for (const auto &md : scene.media) list += (list.empty() ? "" : ", ") + md.name;
        n.error("unknown medium \"%s\" (defined: %s)", name.c_str(),
                list.empty() ? "none; use \"vacuum\"" : list.c_str());
    }
    return m;
}

void parse_default_medium(Scene &scene, Obj &root) {
    if (!root.has("default_medium")) return;
    Node n = root.get("default_medium");
    if (n.j->is_string()) {
        scene.default_medium = medium_ref(scene, n);
        return;
    }
    Obj o(n, "the default medium");
    scene.default_medium = medium_ref(scene, o.get("medium"));
    if (o.has("region")) {
        Obj r(o.get("region"), "a box region");
        scene.region_lo = r.vec3("min");
        scene.region_hi = r.vec3("max");
        r.finish();
        if (!(scene.region_lo.x < scene.region_hi.x && scene.region_lo.y < scene.region_hi.y &&
              scene.region_lo.z < scene.region_hi.z))
            o.get("region").error("min must be below max on every axis");
        check_extent(o.get("region"), "the region", scene.region_lo, scene.region_hi);
        scene.default_region = true;
    }
    o.finish();
}

int material_ref(Scene &scene, Obj &o, const std::string &shape_name) {
    Node n = o.get("material");
    if (n.j->is_object()) {
        Obj mo(n, "a material");
        scene.materials.push_back(parse_material(mo, shape_name + ".material"));
        return int(scene.materials.size() - 1);
    }
    std::string name = n.string();
    int m = scene.find_material(name);
    if (m < 0) {
        std::string list;
        for (const auto &mt : scene.materials) list += (list.empty() ? "" : ", ") + mt.name;
        n.error("unknown material \"%s\" (defined: %s)", name.c_str(), list.empty() ? "none" : list.c_str());
    }
    return m;
}

void parse_waves(Obj &o, HeightfieldParams &p) {
    if (o.has("waves")) {
        Node n = o.get("waves");
        if (!n.j->is_array()) n.error("expected an array of waves");
        for (size_t i = 0; i < n.j->size(); ++i) {
            Obj w(n.at(i), "a wave");
            Wave wave;
            wave.amplitude = w.number_in("amplitude", std::nullopt, 0, HUGE_VAL);
            wave.wavelength = w.number_in("wavelength", std::nullopt, 0, HUGE_VAL, true);
            Node d = w.get("direction");
            glm::dvec2 dir = d.vec2();
            if (!(glm::length(dir) > 0)) d.error("must be a non-zero vector");
            wave.direction = glm::normalize(dir);
            wave.phase = w.number("phase", 0.0) * kPi / 180.0;
            w.finish();
            p.waves.push_back(wave);
        }
    }
    if (o.has("random_waves")) {
        Obj r(o.get("random_waves"), "random waves");
        int count = int(r.integer("count", 16, 1, 4096));
        uint64_t seed = uint64_t(r.integer("seed", 1, 0, (1ll << 53)));
        Node wl = r.get("wavelength");
        glm::dvec2 range = wl.vec2();
        if (!(range.x > 0 && range.y >= range.x)) wl.error("expected [min, max] with 0 < min <= max");
        glm::dvec2 wind(1, 0);
        if (r.has("wind")) {
            Node wn = r.get("wind");
            wind = wn.vec2();
            if (!(glm::length(wind) > 0)) wn.error("must be a non-zero vector");
        }
        double spread = r.number_in("spread", 60.0, 0, 180);
        double rms = r.number_in("rms_height", std::nullopt, 0, HUGE_VAL);
        r.finish();
        auto extra = random_waves(count, seed, range.x, range.y, glm::normalize(wind), spread, rms);
        p.waves.insert(p.waves.end(), extra.begin(), extra.end());
    }
}

std::string join_path(const std::string &dir, const std::string &file) {
    if (file.empty() || file[0] == '/' || dir.empty()) return file;
    return dir + "/" + file;
}

// The default exterior of a medium-transition shape: the default medium where the shape lies
// inside its region (or everywhere, without a region), vacuum where it lies outside; a shape
// straddling the region boundary must say.
int default_exterior(const Scene &scene, const Shape &s, const Node &n) {
    if (!scene.default_region) return scene.default_medium;
    glm::dvec3 lo, hi;
    if (s.is_sphere()) {
        lo = s.center - glm::dvec3(s.radius);
        hi = s.center + glm::dvec3(s.radius);
    } else {
        s.mesh.bounds(lo, hi);
    }
    bool inside = glm::all(glm::greaterThanEqual(lo, scene.region_lo)) &&
                  glm::all(glm::lessThanEqual(hi, scene.region_hi));
    bool outside =
        glm::any(glm::greaterThan(lo, scene.region_hi)) || glm::any(glm::lessThan(hi, scene.region_lo));
    if (inside) return scene.default_medium;
    if (outside) return kVacuum;
    n.error("the shape crosses the boundary of the default medium's region: give its \"exterior\" medium");
}

void parse_sphere(Obj &o, const Xform &x, Shape &s) {
    s.type = ShapeType::Sphere;
    s.center = o.vec3("center", glm::dvec3(0.0));
    s.radius = o.number_in("radius", std::nullopt, 0, HUGE_VAL, true);
    double k = x.uniform_scale();
    if (k < 0) o.get("transform").error("a sphere allows only uniform scaling (use a mesh or bumpy_sphere)");
    s.center = x.point(s.center);
    s.radius *= k;
    s.closed = true;
}

void parse_mesh_shape(Obj &o, const Node &n, Shape &s) {
    s.type = ShapeType::Mesh;
    Node f = o.get("file");
    std::string file = join_path(n.ctx->base_dir, f.string());
    try {
        s.mesh = load_mesh(file);
    } catch (const Error &e) {
        f.error("%s", e.what());
    }
    if (o.has("smooth") && !o.get("smooth").j->is_boolean()) o.get("smooth").error("expected true or false");
    if (o.has("smooth") && !o.get("smooth").j->get<bool>()) s.mesh.normals.clear();
    s.closed = s.mesh.open_edges() == 0;
}

void parse_bumpy_sphere(Obj &o, Shape &s) {
    s.type = ShapeType::BumpySphere;
    BumpySphereParams p;
    p.center = o.vec3("center", glm::dvec3(0.0));
    p.radius = o.number_in("radius", std::nullopt, 0, HUGE_VAL, true);
    p.amplitude = o.number_in("amplitude", 0.1, 0, 0.9);
    p.frequency = o.number_in("frequency", 3.0, 0, 1e4, true);
    p.octaves = int(o.integer("octaves", 2, 1, 16));
    p.seed = uint64_t(o.integer("seed", 1, 0, (1ll << 53)));
    p.subdivisions = int(o.integer("subdivisions", 6, 0, 8));
    s.mesh = make_bumpy_sphere(p);
    s.closed = true;
}

void parse_heightfield(Obj &o, Shape &s) {
    s.type = ShapeType::Heightfield;
    HeightfieldParams p;
    p.center = o.vec3("center", glm::dvec3(0.0));
    Node sz = o.get("size");
    p.size = sz.vec2();
    if (!(p.size.x > 0 && p.size.y > 0)) sz.error("both sizes must be > 0");
    if (o.has("resolution")) {
        Node r = o.get("resolution");
        if (!r.j->is_array() || r.j->size() != 2) r.error("expected [nx, nz]");
        p.nx = int(r.at(0).integer(1, 8192));
        p.nz = int(r.at(1).integer(1, 8192));
        if (double(p.nx) * p.nz > 4.2e6) r.error("at most 4.2 million cells (2048 x 2048)");
    }
    p.time = o.number("time", 0.0);
    p.gravity = o.number_in("gravity", 9.81, 0, HUGE_VAL);
    parse_waves(o, p);
    if (o.has("bottom")) {
        Node b = o.get("bottom");
        p.bottom = b.number();
        p.closed = true;
        if (!(p.bottom < heightfield_min(p)))
            b.error("must lie below the lowest possible trough, y = %g", heightfield_min(p));
    }
    s.mesh = make_heightfield(p);
    s.closed = p.closed;
}

// The shape's geometry by its type (transformed by x); false when it is open by construction
// and cannot bound a medium.
bool parse_geometry(const std::string &type, Obj &o, const Node &n, const Xform &x, Shape &s) {
    if (type == "sphere") {
        parse_sphere(o, x, s);
    } else if (type == "rectangle") {
        s.type = ShapeType::Rectangle;
        glm::dvec3 c = o.vec3("center", glm::dvec3(0.0)), u = o.vec3("edge_u"), v = o.vec3("edge_v");
        if (!(glm::length(glm::cross(u, v)) > 0))
            o.get("edge_v").error("edge_u and edge_v must span a rectangle");
        s.mesh = make_rectangle(c, u, v);
        return false;
    } else if (type == "box") {
        s.type = ShapeType::Box;
        glm::dvec3 lo = o.vec3("min"), hi = o.vec3("max");
        if (!(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z))
            o.get("max").error("max must exceed min on every axis");
        s.mesh = make_box(lo, hi);
        s.closed = true;
    } else if (type == "mesh") {
        parse_mesh_shape(o, n, s);
    } else if (type == "bumpy_sphere") {
        parse_bumpy_sphere(o, s);
    } else if (type == "heightfield") {
        parse_heightfield(o, s);
    } else {
        o.get("type").error(
            "unknown shape type \"%s\" (known: sphere, rectangle, box, mesh, bumpy_sphere, heightfield)",
            type.c_str());
    }
    return true;
}

// Which media the shape separates: given, or implied by a closed dielectric.
void parse_shape_media(Scene &scene, Obj &o, const std::string &type, bool can_bound, Shape &s) {
    const Material &mat = scene.materials[size_t(s.material)];
    bool has_in = o.has("interior"), has_out = o.has("exterior");
    if (has_in || has_out) {
        if (!can_bound) o.node().error("a %s is not closed and cannot bound a medium", type.c_str());
        if (s.type == ShapeType::Mesh && !s.closed)
            o.node().error("the mesh has %zu open edges and cannot bound a medium (it must be closed)",
                           s.mesh.open_edges());
        s.transition = true;
        s.interior = has_in ? medium_ref(scene, o.get("interior")) : kVacuum;
        s.exterior = has_out ? medium_ref(scene, o.get("exterior")) : default_exterior(scene, s, o.node());
    } else if (mat.type == MaterialType::Dielectric && (s.closed || s.type == ShapeType::Heightfield)) {
        // Clear glass or water: nothing inside unless the scene says so.
        s.transition = true;
        s.interior = kVacuum;
        s.exterior = default_exterior(scene, s, o.node());
    }
}

void parse_shape(Scene &scene, const Node &n, size_t index) {
    Obj o(n, "a shape");
    Shape s;
    std::string type = o.string("type");
    s.name = o.string("name", "shapes[" + std::to_string(index) + "]");
    Xform x = parse_transform(o);
    s.material = material_ref(scene, o, s.name);
    const bool can_bound = parse_geometry(type, o, n, x, s);
    transform_mesh(s.mesh, x);
    check_shape_extent(o.node(), s);
    parse_shape_media(scene, o, type, can_bound, s);
    o.finish();
    if (!s.is_sphere() && s.mesh.triangles.empty()) o.node().error("the shape has no triangles");
    scene.shapes.push_back(std::move(s));
}

void parse_light(Scene &scene, const Node &n, size_t index) {
    Obj o(n, "a light");
    Light l;
    std::string type = o.string("type");
    l.name = o.string("name", "lights[" + std::to_string(index) + "]");
    l.power = o.rgb_in("power", std::nullopt, 0, kMaxLightPower);
    Xform x = parse_transform(o);
    auto direction_or_look_at = [&](const glm::dvec3 &from) {
        if (o.has("look_at")) {
            if (o.has("direction")) o.node().error("give either \"direction\" or \"look_at\", not both");
            Node a = o.get("look_at");
            glm::dvec3 d = a.vec3() - from;
            if (!(glm::length(d) > 0)) a.error("look_at coincides with the light's position");
            return glm::normalize(d);
        }
        return o.direction("direction");
    };
    if (type == "point") {
        l.type = LightType::Point;
        l.position = o.vec3("position");
    } else if (type == "spot") {
        l.type = LightType::Spot;
        l.position = o.vec3("position");
        l.direction = direction_or_look_at(l.position);
        l.cone_angle = o.number_in("cone_angle", std::nullopt, kMinSpotConeAngle, 179.9);
        l.falloff_start = o.number_in("falloff_start", std::max(0.0, l.cone_angle - 5.0), 0, l.cone_angle);
    } else if (type == "rectangle") {
        l.type = LightType::Rectangle;
        l.position = o.vec3("center");
        l.edge_u = o.vec3("edge_u");
        l.edge_v = o.vec3("edge_v");
        if (!(glm::length(glm::cross(l.edge_u, l.edge_v)) > 0))
            o.get("edge_v").error("edge_u and edge_v must span a rectangle");
    } else if (type == "sphere") {
        l.type = LightType::Sphere;
        l.position = o.vec3("center");
        l.radius = o.number_in("radius", std::nullopt, 0, HUGE_VAL, true);
    } else if (type == "directional") {
        l.type = LightType::Directional;
        l.position = o.vec3("center");
        l.direction = direction_or_look_at(l.position);
        l.radius = o.number_in("radius", std::nullopt, 0, HUGE_VAL, true);
    } else {
        o.get("type").error("unknown light type \"%s\" (known: point, spot, rectangle, sphere, directional)",
                            type.c_str());
    }
    if (!x.identity()) {
        double k = x.uniform_scale();
        if ((l.type == LightType::Sphere || l.type == LightType::Directional) && k < 0)
            o.get("transform").error("a %s light allows only uniform scaling", type.c_str());
        l.position = x.point(l.position);
        l.direction = glm::normalize(x.vector(l.direction));
        l.edge_u = x.vector(l.edge_u);
        l.edge_v = x.vector(l.edge_v);
        if (k > 0) l.radius *= k;
    }
    o.finish();
    check_light_limits(o.node(), l);
    scene.lights.push_back(l);
}

template <class F>
void parse_array(Obj &root, const char *key, F &&each) {
    if (!root.has(key)) return;
    Node n = root.get(key);
    if (!n.j->is_array()) n.error("expected an array");
    for (size_t i = 0; i < n.j->size(); ++i) each(n.at(i), i);
}

// Rejects duplicate keys, which nlohmann would otherwise resolve silently (last wins).
json parse_json_strict(const std::string &text, const std::string &name) {
    std::vector<std::set<std::string>> keys;
    std::string dup;
    auto cb = [&](int depth, json::parse_event_t ev, json &parsed) {
        (void)depth;
        if (ev == json::parse_event_t::object_start)
            keys.emplace_back();
        else if (ev == json::parse_event_t::object_end)
            keys.pop_back();
        else if (ev == json::parse_event_t::key && !keys.empty() && dup.empty()) {
            std::string k = parsed.get<std::string>();
            if (!keys.back().insert(k).second) dup = k;
        }
        return true;
    };
    json j;
    try {
        j = json::parse(text, cb);
    } catch (const json::exception &e) {
        std::string msg = e.what();
        size_t close = msg.find("] ");
        if (msg.rfind("[json.exception", 0) == 0 && close != std::string::npos) msg = msg.substr(close + 2);
        fail("%s: invalid JSON: %s", name.c_str(), msg.c_str());
    }
    if (!dup.empty())
        fail("%s: invalid JSON: the key \"%s\" appears twice in one object", name.c_str(), dup.c_str());
    return j;
}

// A shape lying on a face of the default medium's region is a coincident surface: which of
// the two a ray meets first is up to rounding, and where the region's face wins, a ray
// crosses into vacuum just in front of the shape (examples/smoke's floor, on its region's
// bottom until 2026-12-18, rendered speckled: docs/method.md §20). Said once per shape.
void warn_region_contacts(const Scene &scene) {
    const glm::dvec3 &lo = scene.region_lo, &hi = scene.region_hi;
    for (const Shape &s : scene.shapes) {
        if (s.is_sphere()) continue;
        const auto on_face = [&](const glm::uvec3 &t, int a, double plane) {
            const double tol = 1e-6 * (1 + std::fabs(plane));
            glm::dvec3 tlo(HUGE_VAL), thi(-HUGE_VAL);
            for (int k = 0; k < 3; ++k) {
                const glm::dvec3 v(s.mesh.positions[t[k]]);
                if (!(std::fabs(v[a] - plane) <= tol)) return false;
                tlo = glm::min(tlo, v);
                thi = glm::max(thi, v);
            }
            for (int b = 0; b < 3; ++b)  // the triangle overlaps the face, not just its edge
                if (b != a && !(std::min(thi[b], hi[b]) > std::max(tlo[b], lo[b]))) return false;
            return true;
        };
        for (const glm::uvec3 &t : s.mesh.triangles)
            for (int a = 0; a < 3; ++a)
                for (double plane : {lo[a], hi[a]})
                    if (on_face(t, a, plane)) {
                        warn(
                            "%s: shape '%s' lies on the default medium's region, in its face %c = %g: "
                            "rays meet the two in an order rounding decides; move the region off it",
                            scene.path.c_str(), s.name.c_str(), "xyz"[a], plane);
                        goto next_shape;
                    }
    next_shape:;
    }
}

// Area lights are geometry (scene version 2): each gets a shape of material Emitter, so that
// eye rays see it and photons and shadow rays stop at it. They come after the file's shapes
// and before the default region, which stays the last shape.
void add_light_shapes(Scene &scene) {
    int emitter = -1;
    for (size_t i = 0; i < scene.lights.size(); ++i) {
        const Light &l = scene.lights[i];
        if (l.type != LightType::Rectangle && l.type != LightType::Sphere) continue;
        if (emitter < 0) {
            Material m;
            m.name = "(area light)";
            m.type = MaterialType::Emitter;
            scene.materials.push_back(m);
            emitter = int(scene.materials.size() - 1);
        }
        Shape s;
        s.name = l.name;
        s.material = emitter;
        s.light = int(i);
        if (l.type == LightType::Rectangle) {
            s.type = ShapeType::Rectangle;
            s.mesh = make_rectangle(l.position, l.edge_u, l.edge_v);
        } else {
            s.type = ShapeType::Sphere;
            s.center = l.position;
            s.radius = l.radius;
            s.closed = true;
        }
        scene.shapes.push_back(std::move(s));
    }
}

}  // namespace

Scene parse_scene(const std::string &text, const std::string &name, const std::string &base_dir,
                  double frame) {
    if (!std::isfinite(frame)) fail("%s: the frame must be finite", name.c_str());
    json j = parse_json_strict(text, name);
    Ctx ctx{name, base_dir, frame};
    Scene scene;
    scene.path = name;
    scene.frame = frame;
    Obj root(Node{&ctx, &j, ""}, "the scene");
    scene.units = root.string("units", "m");
    if (scene.units.empty() || !Metadata::valid_value(scene.units))
        root.get("units").error("must be a non-empty single-line string");
    parse_camera(scene, root);
    parse_media(scene, root);
    check_medium_limits(scene, root);
    parse_default_medium(scene, root);
    parse_materials(scene, root);
    parse_array(root, "shapes", [&](const Node &n, size_t i) { parse_shape(scene, n, i); });
    parse_array(root, "lights", [&](const Node &n, size_t i) { parse_light(scene, n, i); });
    root.finish();
    if (scene.lights.empty()) root.node().error("the scene has no lights");
    add_light_shapes(scene);
    if (scene.default_region) {
        warn_region_contacts(scene);
        Material m;
        m.name = "default_medium.region";
        m.type = MaterialType::Interface;
        scene.materials.push_back(m);
        Shape s;
        s.name = "default_medium.region";
        s.type = ShapeType::Region;
        s.material = int(scene.materials.size() - 1);
        s.transition = true;
        s.interior = scene.default_medium;
        s.exterior = kVacuum;
        s.closed = true;
        s.mesh = make_box(scene.region_lo, scene.region_hi);
        scene.shapes.push_back(std::move(s));
    }
    return scene;
}

Scene load_scene(const std::string &path, double frame) {
    std::string text = read_text_file(path, kMaxSceneFileBytes, "a scene file");
    size_t slash = path.rfind('/');
    std::string dir = slash == std::string::npos ? "" : path.substr(0, slash == 0 ? 1 : slash);
    Scene scene = parse_scene(text, path, dir, frame);
    scene.file_crc32 = crc32(text.data(), text.size());
    return scene;
}

}  // namespace vp
