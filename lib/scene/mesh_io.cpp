#include "scene/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>

#include "util/error.h"
#include "io/stream.h"

namespace vp {

namespace {
void check_finite(const std::string &path, const char *what, size_t i, const glm::vec3 &v) {
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
        fail("%s: %s %zu is not finite", path.c_str(), what, i + 1);
}
// tinyobjloader reads face indices into an int and lets a larger one wrap (4000000000 became
// vertex -294967292): such indices are refused here, as written in the file.
void check_obj_indices(const std::string &path, const std::string &text) {
    size_t line = 0;
    for (size_t pos = 0; pos < text.size();) {
        size_t end = std::min(text.find('\n', pos), text.size());
        ++line;
        size_t i = pos;
        while (i < end && (text[i] == ' ' || text[i] == '\t')) ++i;
        if (i + 1 < end && text[i] == 'f' && (text[i + 1] == ' ' || text[i + 1] == '\t')) {
            for (i += 1; i < end;) {
                if (!std::isdigit((unsigned char)text[i])) {
                    ++i;
                    continue;
                }
                size_t j = i;
                while (j < end && std::isdigit((unsigned char)text[j])) ++j;
                std::string digits = text.substr(i, j - i);
                if (j - i > 10 || std::stoull(digits) > 0x7FFFFFFFull)
                    fail("%s: line %zu: face index %s is out of range (at most 2147483647)", path.c_str(),
                         line, digits.c_str());
                i = j;
            }
        }
        pos = end + 1;
    }
}
}  // namespace

TriangleMesh load_obj(const std::string &path) {
    std::string text = read_text_file(path, kMaxMeshFileBytes, "a mesh file");
    check_obj_indices(path, text);
    std::istringstream in(text);
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warn, err;
    // No MaterialReader: mtllib lines are ignored (materials come from the scene file).
    bool ok = tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &in, nullptr, true, false);
    if (!ok || !err.empty()) {
        std::string msg = err.empty() ? std::string("cannot parse") : err;
        while (!msg.empty() && (msg.back() == '\n' || msg.back() == '\r')) msg.pop_back();
        fail("%s: %s", path.c_str(), msg.c_str());
    }
    size_t nv = attrib.vertices.size() / 3, nn = attrib.normals.size() / 3;
    bool use_normals = nn > 0;
    for (const auto &s : shapes)
        for (const auto &ix : s.mesh.indices)
            if (ix.normal_index < 0) use_normals = false;
    TriangleMesh m;
    // One mesh vertex per distinct (position, normal) pair.
    std::map<std::pair<int, int>, uint32_t> vid;
    auto vertex = [&](const tinyobj::index_t &ix) -> uint32_t {
        int vi = ix.vertex_index, ni = use_normals ? ix.normal_index : -1;
        if (vi < 0 || size_t(vi) >= nv) fail("%s: face refers to vertex %d of %zu", path.c_str(), vi + 1, nv);
        if (use_normals && size_t(ni) >= nn)
            fail("%s: face refers to normal %d of %zu", path.c_str(), ni + 1, nn);
        auto key = std::make_pair(vi, ni);
        auto it = vid.find(key);
        if (it != vid.end()) return it->second;
        glm::vec3 p(attrib.vertices[3 * vi], attrib.vertices[3 * vi + 1], attrib.vertices[3 * vi + 2]);
        check_finite(path, "vertex", size_t(vi), p);
        m.positions.push_back(p);
        if (use_normals) {
            glm::vec3 n(attrib.normals[3 * ni], attrib.normals[3 * ni + 1], attrib.normals[3 * ni + 2]);
            check_finite(path, "normal", size_t(ni), n);
            float len = glm::length(n);
            if (!(len > 0)) fail("%s: normal %d has zero length", path.c_str(), ni + 1);
            m.normals.push_back(n / len);
        }
        return vid[key] = uint32_t(m.positions.size() - 1);
    };
    for (const auto &s : shapes) {
        size_t off = 0;
        for (size_t f = 0; f < s.mesh.num_face_vertices.size(); ++f) {
            size_t k = s.mesh.num_face_vertices[f];
            if (k != 3) fail("%s: face with %zu vertices after triangulation", path.c_str(), k);
            m.triangles.push_back({vertex(s.mesh.indices[off]), vertex(s.mesh.indices[off + 1]),
                                   vertex(s.mesh.indices[off + 2])});
            off += k;
        }
    }
    if (m.triangles.empty()) fail("%s: no faces", path.c_str());
    return m;
}

namespace {

enum class PlyType { I8, U8, I16, U16, I32, U32, F32, F64 };

struct PlyProperty {
    std::string name;
    PlyType type = PlyType::F32;
    bool list = false;
    PlyType count_type = PlyType::U8;
};

struct PlyElement {
    std::string name;
    uint64_t count = 0;
    std::vector<PlyProperty> props;
};

bool parse_ply_type(const std::string &s, PlyType &t) {
    static const std::map<std::string, PlyType> names = {
        {"char", PlyType::I8},    {"int8", PlyType::I8},     {"uchar", PlyType::U8},
        {"uint8", PlyType::U8},   {"short", PlyType::I16},   {"int16", PlyType::I16},
        {"ushort", PlyType::U16}, {"uint16", PlyType::U16},  {"int", PlyType::I32},
        {"int32", PlyType::I32},  {"uint", PlyType::U32},    {"uint32", PlyType::U32},
        {"float", PlyType::F32},  {"float32", PlyType::F32}, {"double", PlyType::F64},
        {"float64", PlyType::F64}};
    auto it = names.find(s);
    if (it == names.end()) return false;
    t = it->second;
    return true;
}

size_t ply_type_size(PlyType t) {
    switch (t) {
    case PlyType::I8:
    case PlyType::U8: return 1;
    case PlyType::I16:
    case PlyType::U16: return 2;
    case PlyType::I32:
    case PlyType::U32:
    case PlyType::F32: return 4;
    case PlyType::F64: return 8;
    }
    return 4;
}

// Reads the body value by value, in ascii or binary of either byte order.
class PlyBody {
public:
    PlyBody(const std::string &path, const std::string &data, size_t pos, int format)
        : path_(path), data_(data), pos_(pos), format_(format) {}

    double value(PlyType t, const char *what, uint64_t index) {
        return format_ == 0 ? ascii(what, index) : binary(t, what, index);
    }
    // Ascii bodies: the rest of the current line must be empty after each element.
    void end_element(const char *what, uint64_t index) {
        if (format_ != 0) return;
        while (pos_ < data_.size() && (data_[pos_] == ' ' || data_[pos_] == '\t' || data_[pos_] == '\r'))
            ++pos_;
        if (pos_ < data_.size() && data_[pos_] != '\n')
            fail("%s: %s %llu: extra values on the line", path_.c_str(), what, (unsigned long long)index + 1);
        if (pos_ < data_.size()) ++pos_;
    }
    size_t remaining() const { return data_.size() - pos_; }

private:
    double ascii(const char *what, uint64_t index) {
        while (pos_ < data_.size() && (data_[pos_] == ' ' || data_[pos_] == '\t' || data_[pos_] == '\r'))
            ++pos_;
        if (pos_ >= data_.size() || data_[pos_] == '\n')
            fail("%s: %s %llu: too few values", path_.c_str(), what, (unsigned long long)index + 1);
        const char *start = data_.c_str() + pos_;
        char *end = nullptr;
        double v = std::strtod(start, &end);
        if (end == start)
            fail("%s: %s %llu: not a number", path_.c_str(), what, (unsigned long long)index + 1);
        pos_ += size_t(end - start);
        return v;
    }
    double binary(PlyType t, const char *what, uint64_t index) {
        size_t n = ply_type_size(t);
        if (pos_ + n > data_.size())
            fail("%s: truncated in %s %llu", path_.c_str(), what, (unsigned long long)index + 1);
        unsigned char b[8];
        std::memcpy(b, data_.data() + pos_, n);
        pos_ += n;
        bool little = format_ == 1;
        if (!little) std::reverse(b, b + n);
        switch (t) {
        case PlyType::I8: return double(int8_t(b[0]));
        case PlyType::U8: return double(b[0]);
        case PlyType::I16: {
            int16_t v;
            std::memcpy(&v, b, 2);
            return v;
        }
        case PlyType::U16: {
            uint16_t v;
            std::memcpy(&v, b, 2);
            return v;
        }
        case PlyType::I32: {
            int32_t v;
            std::memcpy(&v, b, 4);
            return v;
        }
        case PlyType::U32: {
            uint32_t v;
            std::memcpy(&v, b, 4);
            return v;
        }
        case PlyType::F32: {
            float v;
            std::memcpy(&v, b, 4);
            return v;
        }
        case PlyType::F64: {
            double v;
            std::memcpy(&v, b, 8);
            return v;
        }
        }
        return 0;
    }
    const std::string &path_;
    const std::string &data_;
    size_t pos_;
    int format_;  // 0 ascii, 1 little endian, 2 big endian
};

}  // namespace

TriangleMesh load_ply(const std::string &path) {
    std::string data = read_text_file(path, kMaxMeshFileBytes, "a mesh file");
    size_t pos = 0;
    int line_no = 0;
    auto next_line = [&](std::string &line) {
        if (pos >= data.size()) fail("%s: the header has no end_header line", path.c_str());
        size_t nl = data.find('\n', pos);
        if (nl == std::string::npos) fail("%s: the header has no end_header line", path.c_str());
        line = data.substr(pos, nl - pos);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        pos = nl + 1;
        ++line_no;
    };
    std::string line;
    next_line(line);
    if (line != "ply") fail("%s: not a PLY file (the first line is not 'ply')", path.c_str());
    int format = -1;
    std::vector<PlyElement> elements;
    for (;;) {
        next_line(line);
        std::istringstream ls(line);
        std::string kw;
        ls >> kw;
        auto bad = [&](const char *why) { fail("%s: line %d: %s", path.c_str(), line_no, why); };
        if (kw == "end_header") break;
        if (kw == "comment" || kw == "obj_info") continue;
        if (kw == "format") {
            std::string f, ver;
            ls >> f >> ver;
            if (ver != "1.0") bad("unsupported PLY version (expected 1.0)");
            if (f == "ascii")
                format = 0;
            else if (f == "binary_little_endian")
                format = 1;
            else if (f == "binary_big_endian")
                format = 2;
            else
                bad("unknown format");
        } else if (kw == "element") {
            PlyElement e;
            long long count = -1;
            if (!(ls >> e.name >> count) || count < 0) bad("malformed element line");
            e.count = uint64_t(count);
            elements.push_back(e);
        } else if (kw == "property") {
            if (elements.empty()) bad("property before any element");
            PlyProperty p;
            std::string t;
            ls >> t;
            if (t == "list") {
                std::string ct, it;
                ls >> ct >> it >> p.name;
                p.list = true;
                if (!parse_ply_type(ct, p.count_type) || !parse_ply_type(it, p.type))
                    bad("unknown property type");
            } else {
                ls >> p.name;
                if (!parse_ply_type(t, p.type)) bad("unknown property type");
            }
            if (p.name.empty()) bad("property without a name");
            elements.back().props.push_back(p);
        } else {
            bad("unknown header keyword");
        }
    }
    if (format < 0) fail("%s: the header has no format line", path.c_str());

    TriangleMesh m;
    PlyBody body(path, data, pos, format);
    bool have_vertices = false, have_faces = false;
    for (const PlyElement &e : elements) {
        int ix = -1, iy = -1, iz = -1, inx = -1, iny = -1, inz = -1, iface = -1;
        for (size_t k = 0; k < e.props.size(); ++k) {
            const std::string &n = e.props[k].name;
            if (e.props[k].list) {
                if (n == "vertex_indices" || n == "vertex_index") iface = int(k);
                continue;
            }
            if (n == "x") ix = int(k);
            if (n == "y") iy = int(k);
            if (n == "z") iz = int(k);
            if (n == "nx") inx = int(k);
            if (n == "ny") iny = int(k);
            if (n == "nz") inz = int(k);
        }
        bool is_vertex = e.name == "vertex", is_face = e.name == "face";
        if (is_vertex && (ix < 0 || iy < 0 || iz < 0))
            fail("%s: element vertex lacks an x, y or z property", path.c_str());
        if (is_face && iface < 0) fail("%s: element face lacks a vertex_indices list", path.c_str());
        bool normals = is_vertex && inx >= 0 && iny >= 0 && inz >= 0;
        // A count larger than the bytes left cannot be real: refuse before allocating.
        if (e.count > body.remaining())
            fail("%s: element %s claims %llu entries, more than the file holds", path.c_str(), e.name.c_str(),
                 (unsigned long long)e.count);
        if (is_vertex) {
            m.positions.reserve(e.count);
            if (normals) m.normals.reserve(e.count);
        }
        const char *what = is_vertex ? "vertex" : is_face ? "face" : e.name.c_str();
        std::vector<double> vals(e.props.size());
        std::vector<uint32_t> poly;
        for (uint64_t i = 0; i < e.count; ++i) {
            for (size_t k = 0; k < e.props.size(); ++k) {
                const PlyProperty &p = e.props[k];
                if (!p.list) {
                    vals[k] = body.value(p.type, what, i);
                    continue;
                }
                double c = body.value(p.count_type, what, i);
                if (!(c >= 0) || c != std::floor(c) || c > 1e6)
                    fail("%s: %s %llu: bad list length", path.c_str(), what, (unsigned long long)i + 1);
                if (int(k) == iface) poly.clear();
                for (uint64_t j = 0; j < uint64_t(c); ++j) {
                    double v = body.value(p.type, what, i);
                    if (int(k) == iface) {
                        if (!(v >= 0) || v != std::floor(v) || v >= 4294967295.0)
                            fail("%s: face %llu: bad vertex index", path.c_str(), (unsigned long long)i + 1);
                        poly.push_back(uint32_t(v));
                    }
                }
            }
            body.end_element(what, i);
            if (is_vertex) {
                // static_cast, not float(...): "p(float(vals[i]), ...)" parses as a function declaration
                // to clang 14 (the most vexing parse).
                glm::vec3 p(static_cast<float>(vals[size_t(ix)]), static_cast<float>(vals[size_t(iy)]),
                            static_cast<float>(vals[size_t(iz)]));
                check_finite(path, "vertex", i, p);
                m.positions.push_back(p);
                if (normals) {
                    glm::vec3 n(static_cast<float>(vals[size_t(inx)]), static_cast<float>(vals[size_t(iny)]),
                                static_cast<float>(vals[size_t(inz)]));
                    check_finite(path, "normal of vertex", i, n);
                    float len = glm::length(n);
                    m.normals.push_back(len > 0 ? n / len : glm::vec3(0.f));
                }
            } else if (is_face) {
                if (poly.size() < 3)
                    fail("%s: face %llu has fewer than 3 vertices", path.c_str(), (unsigned long long)i + 1);
                for (size_t j = 1; j + 1 < poly.size(); ++j)
                    m.triangles.push_back({poly[0], poly[j], poly[j + 1]});
            }
        }
        have_vertices |= is_vertex;
        have_faces |= is_face;
    }
    if (!have_vertices) fail("%s: no vertex element", path.c_str());
    if (!have_faces || m.triangles.empty()) fail("%s: no faces", path.c_str());
    for (size_t i = 0; i < m.triangles.size(); ++i)
        for (int k = 0; k < 3; ++k)
            if (m.triangles[i][k] >= m.positions.size())
                fail("%s: face refers to vertex %u but there are %zu", path.c_str(), m.triangles[i][k] + 1,
                     m.positions.size());
    // Zero-length normals make smooth shading meaningless: fall back to flat.
    for (const glm::vec3 &n : m.normals)
        if (n == glm::vec3(0.f)) {
            m.normals.clear();
            break;
        }
    return m;
}

TriangleMesh load_mesh(const std::string &path) {
    std::string ext;
    size_t dot = path.rfind('.');
    if (dot != std::string::npos) ext = path.substr(dot + 1);
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    if (ext == "obj") return load_obj(path);
    if (ext == "ply") return load_ply(path);
    fail("%s: unknown mesh format (expected .obj or .ply)", path.c_str());
}

}  // namespace vp
