#include "io/inspect.h"

#include "io/any_file.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <limits>
#include <vector>

#include "io/gmm_file.h"
#include "io/gmm_tree_file.h"
#include "io/beam_file.h"
#include "io/photon_file.h"

namespace vp {

namespace {

struct Bounds {
    glm::dvec3 lo{std::numeric_limits<double>::infinity()}, hi{-std::numeric_limits<double>::infinity()};
    void add(const glm::dvec3 &p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    bool empty() const { return lo.x > hi.x; }
    std::string str() const {
        if (empty()) return "(empty)";
        return strprintf("[%.6g %.6g %.6g] .. [%.6g %.6g %.6g]", lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
    }
};

struct Running {  // min / mean / max of a scalar
    double lo = std::numeric_limits<double>::infinity(), hi = -lo, sum = 0;
    uint64_t n = 0;
    void add(double v) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        sum += v;
        ++n;
    }
    std::string str(const char *fmt = "%.6g") const {
        if (!n) return "(none)";
        return strprintf(fmt, lo) + " / " + strprintf(fmt, sum / double(n)) + " / " + strprintf(fmt, hi);
    }
};

std::string rgb(const glm::dvec3 &c) { return strprintf("%.6g %.6g %.6g", c.x, c.y, c.z); }

void print_metadata(const Metadata &m, FILE *out) {
    if (m.empty()) return;
    std::fprintf(out, "metadata:\n");
    for (const auto &e : m.entries()) {
        // Control characters (ESC, BEL) would reach the terminal raw: shown as \xNN.
        std::string v;
        for (char c : e.second) {
            unsigned char u = (unsigned char)c;
            if (c == '\t')
                v += ' ';
            else if (u < 0x20 || u == 0x7F)
                v += strprintf("\\x%02x", u);
            else
                v += c;
        }
        std::fprintf(out, "  %s=%s\n", e.first.c_str(), v.c_str());
    }
}

// A concatenation of files (cat a b > c) is valid, and each part keeps its own metadata: the
// first batch's is the file's; a batch whose metadata differs from the batch before starts a
// part, shown after it.
class BatchMetadata {
public:
    void add(size_t batch, const Metadata &m) {
        if (parts_.empty() || parts_.back().second.entries() != m.entries()) parts_.push_back({batch, m});
    }
    void print(FILE *out) const {
        if (parts_.empty()) return;
        print_metadata(parts_[0].second, out);
        if (parts_.size() > 1)
            std::fprintf(out, "parts (batches whose metadata differs): %zu\n", parts_.size());
        for (size_t i = 1; i < parts_.size(); ++i) {
            std::fprintf(out, "from batch %zu on:\n", parts_[i].first);
            print_metadata(parts_[i].second, out);
        }
    }

private:
    std::vector<std::pair<size_t, Metadata>> parts_;
};

void print_header_line(const std::string &path, FileKind k, const UnitHeader &h, FILE *out) {
    std::fprintf(out, "file: %s\nkind: %s\nversion: %u.%u\nrecord bytes: %u\n", path.c_str(), kind_name(k),
                 h.major, h.minor, h.record_bytes);
}

void summary_photons(InputStream &in, const std::string &path, FILE *out) {
    PhotonReader reader(in);
    PhotonBatch b;
    BatchMetadata metas;
    uint64_t paths = 0, n = 0, surface = 0, caustic = 0;
    glm::dvec3 power(0.0);
    Bounds box;
    Running pw, depth;
    while (reader.next(b)) {
        metas.add(reader.batches(), b.meta);
        paths += b.paths;
        for (const Photon &p : b.photons) {
            ++n;
            power += glm::dvec3(p.power);
            box.add(glm::dvec3(p.pos));
            pw.add((double(p.power.x) + p.power.y + p.power.z) / 3);
            depth.add(p.depth);
            if (p.flags & kPhotonSurface) ++surface;
            if (p.flags & kPhotonCaustic) ++caustic;
        }
    }
    print_header_line(path, FileKind::Photons, reader.last_header(), out);
    std::fprintf(out,
                 "batches: %zu\nphotons: %" PRIu64 " (volume %" PRIu64 ", surface %" PRIu64
                 ", caustic %" PRIu64 ")\n",
                 reader.batches(), n, n - surface, surface, caustic);
    std::fprintf(out, "emitted paths: %" PRIu64 "\n", paths);
    std::fprintf(out, "bounds: %s\n", box.str().c_str());
    std::fprintf(out, "stored power (sum, RGB): %s\n", rgb(power).c_str());
    std::fprintf(out, "flux (sum / paths) [W]: %s\n",
                 rgb(paths ? power / double(paths) : glm::dvec3(0.0)).c_str());
    std::fprintf(out, "power per photon (min/mean/max of RGB mean): %s\n", pw.str().c_str());
    std::fprintf(out, "depth (min/mean/max): %s\n", depth.str("%.3g").c_str());
    std::fprintf(out, "size: %" PRIu64 " bytes\n", in.offset());
    metas.print(out);
}

void summary_beams(InputStream &in, const std::string &path, FILE *out) {
    BeamReader reader(in);
    BeamBatch b;
    BatchMetadata metas;
    uint64_t paths = 0, n = 0, caustic = 0, grid = 0;
    glm::dvec3 power(0.0);
    Bounds box;
    Running len, depth;
    while (reader.next(b)) {
        metas.add(reader.batches(), b.meta);
        paths += b.paths;
        for (const Beam &e : b.beams) {
            ++n;
            power += glm::dvec3(e.power);
            box.add(glm::dvec3(e.start));
            box.add(glm::dvec3(e.start) + double(e.length) * glm::dvec3(e.dir));
            len.add(e.length);
            depth.add(e.depth);
            if (e.flags & kBeamCaustic) ++caustic;
            if (e.flags & kBeamGrid) ++grid;
        }
    }
    print_header_line(path, FileKind::Beams, reader.last_header(), out);
    std::fprintf(out, "batches: %zu\nbeams: %" PRIu64 " (caustic %" PRIu64 ", grid %" PRIu64 ")\n",
                 reader.batches(), n, caustic, grid);
    std::fprintf(out, "emitted paths: %" PRIu64 "\n", paths);
    std::fprintf(out, "bounds: %s\n", box.str().c_str());
    std::fprintf(out, "power at the starts (sum / paths) [W]: %s\n",
                 rgb(paths ? power / double(paths) : glm::dvec3(0.0)).c_str());
    std::fprintf(out, "length (min/mean/max): %s\n", len.str().c_str());
    std::fprintf(out, "depth (min/mean/max): %s\n", depth.str("%.3g").c_str());
    std::fprintf(out, "size: %" PRIu64 " bytes\n", in.offset());
    metas.print(out);
}

void summarise_gaussians(const std::vector<Gaussian> &gs, FILE *out, const char *noun) {
    glm::dvec3 power(0.0);
    double wsum = 0;
    Bounds box;
    Running sd_min, sd_max;
    for (const auto &g : gs) {
        power += g.power;
        wsum += g.weight;
        box.add(g.mean);
        Eigen3 e(g.cov);
        sd_min.add(std::sqrt(std::max(e.values[0], 0.0)));
        sd_max.add(std::sqrt(std::max(e.values[2], 0.0)));
    }
    std::fprintf(out, "%s: %zu\n", noun, gs.size());
    std::fprintf(out, "weight sum: %.9g\n", wsum);
    std::fprintf(out, "power (sum, RGB) [W]: %s\n", rgb(power).c_str());
    std::fprintf(out, "means bounds: %s\n", box.str().c_str());
    std::fprintf(out, "smallest std-dev (min/mean/max): %s\n", sd_min.str().c_str());
    std::fprintf(out, "largest std-dev (min/mean/max): %s\n", sd_max.str().c_str());
}

void summary_gmm(InputStream &in, const std::string &path, FILE *out) {
    UnitHeader h;
    Gmm gmm = read_gmm(in, &h);
    print_header_line(path, FileKind::Gmm, h, out);
    summarise_gaussians(gmm.components, out, "components");
    std::fprintf(out, "size: %" PRIu64 " bytes\n", in.offset());
    print_metadata(gmm.meta, out);
}

void summary_tree(InputStream &in, const std::string &path, FILE *out) {
    UnitHeader h;
    GmmTree t = read_gmm_tree(in, &h);
    print_header_line(path, FileKind::GmmTree, h, out);
    std::fprintf(out, "nodes: %zu\nleaves: %u\n", t.nodes.size(), t.leaf_count);
    if (!t.nodes.empty()) {
        // Depth of each node from the root; nodes are stored children-first, so walk backwards.
        std::vector<uint32_t> depth(t.nodes.size(), 0);
        Running leaf_depth;
        for (size_t i = t.nodes.size(); i-- > 0;) {
            const TreeNode &n = t.nodes[i];
            if (!n.is_leaf()) depth[n.left] = depth[n.right] = depth[i] + 1;
        }
        for (uint32_t i = 0; i < t.leaf_count; ++i) leaf_depth.add(depth[i]);
        std::fprintf(out, "leaf depth (min/mean/max): %s\n", leaf_depth.str("%.3g").c_str());
        const TreeNode &r = t.nodes[t.root()];
        std::fprintf(out, "root power [W]: %s\n", rgb(r.g.power).c_str());
        std::fprintf(out, "root box: [%.6g %.6g %.6g] .. [%.6g %.6g %.6g]\n", r.box_min.x, r.box_min.y,
                     r.box_min.z, r.box_max.x, r.box_max.y, r.box_max.z);
        summarise_gaussians(tree_leaves(t), out, "leaf components");
    }
    std::fprintf(out, "size: %" PRIu64 " bytes\n", in.offset());
    print_metadata(t.meta, out);
}

// ---- dumps ----------------------------------------------------------------------------

std::string jstr(const std::string &s) {
    std::string o = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\')
            o += '\\', o += c;
        else if (c == '\t')
            o += "\\t";
        else if ((unsigned char)c < 0x20)
            o += strprintf("\\u%04x", c);
        else
            o += c;
    }
    return o + "\"";
}

// %.9g round-trips any float32 exactly.
std::string f9(double v) { return strprintf("%.9g", v); }
std::string vec_json(const glm::dvec3 &v) { return "[" + f9(v.x) + "," + f9(v.y) + "," + f9(v.z) + "]"; }
std::string csv3(const glm::dvec3 &v) { return f9(v.x) + "," + f9(v.y) + "," + f9(v.z); }
std::string link(uint32_t v) { return v == kNoNode ? "-1" : std::to_string(v); }

std::string meta_json(const Metadata &m) {
    std::string s = "[";
    bool first = true;
    for (const auto &e : m.entries()) {
        s += (first ? "" : ",") + std::string("[") + jstr(e.first) + "," + jstr(e.second) + "]";
        first = false;
    }
    return s + "]";
}

std::string gaussian_json(const Gaussian &g) {
    std::string s = "\"power\":" + vec_json(g.power) + ",\"mean\":" + vec_json(g.mean) + ",\"cov\":[";
    for (int i = 0; i < 6; ++i) s += (i ? "," : "") + f9(g.cov.data()[i]);
    return s + "],\"weight\":" + f9(g.weight) + ",\"lobe_direct\":" + f9(g.direct) + ",\"lobe_kappa\":[" +
           f9(g.direct_lobe.kappa) + "," + f9(g.lobe.kappa) + "],\"lobe_mu\":[" + vec_json(g.direct_lobe.mu) +
           "," + vec_json(g.lobe.mu) + "],\"lobe_alpha\":[" + f9(g.direct_lobe.alpha) + "," +
           f9(g.lobe.alpha) + "]";
}

std::string gaussian_csv(const Gaussian &g) {
    std::string s = f9(g.power.x) + "," + f9(g.power.y) + "," + f9(g.power.z) + "," + f9(g.mean.x) + "," +
                    f9(g.mean.y) + "," + f9(g.mean.z);
    for (int i = 0; i < 6; ++i) s += "," + f9(g.cov.data()[i]);
    s += "," + f9(g.weight) + "," + f9(g.direct);
    for (const Lobe *l : {&g.direct_lobe, &g.lobe})
        s += "," + f9(l->kappa) + "," + f9(l->mu.x) + "," + f9(l->mu.y) + "," + f9(l->mu.z) + "," +
             f9(l->alpha);
    return s;
}
const char *kGaussCsvHeader =
    "power_r,power_g,power_b,mean_x,mean_y,mean_z,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz,weight,"
    "lobe_direct,direct_kappa,direct_mu_x,direct_mu_y,direct_mu_z,direct_alpha,lobe_kappa,lobe_mu_x,lobe_mu_"
    "y,"
    "lobe_mu_z,lobe_alpha";

void dump_photons(InputStream &in, DumpFormat fmt, uint64_t limit, FILE *out) {
    PhotonReader reader(in);
    PhotonBatch b;
    uint64_t written = 0;
    if (fmt == DumpFormat::Csv)
        std::fprintf(out, "batch,x,y,z,power_r,power_g,power_b,dir_x,dir_y,dir_z,depth,flags,batch_paths\n");
    else
        std::fprintf(out, "{\"kind\":\"photons\",\"batches\":[");
    while (reader.next(b)) {
        size_t bi = reader.batches();
        if (fmt == DumpFormat::Json)
            std::fprintf(out, "%s\n{\"paths\":%" PRIu64 ",\"metadata\":%s,\"photons\":[", bi > 1 ? "," : "",
                         b.paths, meta_json(b.meta).c_str());
        bool first = true;
        for (const Photon &p : b.photons) {
            if (limit && written >= limit) break;
            ++written;
            if (fmt == DumpFormat::Csv) {
                std::fprintf(out, "%zu,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u,%u,%" PRIu64 "\n", bi,
                             p.pos.x, p.pos.y, p.pos.z, p.power.x, p.power.y, p.power.z, p.dir.x, p.dir.y,
                             p.dir.z, p.depth, p.flags, b.paths);
            } else {
                std::fprintf(out, "%s\n{\"pos\":%s,\"power\":%s,\"dir\":%s,\"depth\":%u,\"flags\":%u}",
                             first ? "" : ",", vec_json(glm::dvec3(p.pos)).c_str(),
                             vec_json(glm::dvec3(p.power)).c_str(), vec_json(glm::dvec3(p.dir)).c_str(),
                             p.depth, p.flags);
                first = false;
            }
        }
        if (fmt == DumpFormat::Json) std::fprintf(out, "]}");
    }
    if (fmt == DumpFormat::Json) std::fprintf(out, "]}\n");
}

void dump_beams(InputStream &in, DumpFormat fmt, uint64_t limit, FILE *out) {
    BeamReader reader(in);
    BeamBatch b;
    uint64_t written = 0;
    if (fmt == DumpFormat::Csv)
        std::fprintf(out,
                     "batch,x,y,z,dir_x,dir_y,dir_z,length,power_r,power_g,power_b,sigma_s_r,sigma_s_g,"
                     "sigma_s_b,sigma_t_r,sigma_t_g,sigma_t_b,depth,flags,medium,batch_paths\n");
    else
        std::fprintf(out, "{\"kind\":\"beams\",\"batches\":[");
    while (reader.next(b)) {
        size_t bi = reader.batches();
        if (fmt == DumpFormat::Json)
            std::fprintf(out, "%s\n{\"paths\":%" PRIu64 ",\"metadata\":%s,\"beams\":[", bi > 1 ? "," : "",
                         b.paths, meta_json(b.meta).c_str());
        bool first = true;
        for (const Beam &e : b.beams) {
            if (limit && written >= limit) break;
            ++written;
            auto v = [](const glm::vec3 &x) { return glm::dvec3(x); };
            if (fmt == DumpFormat::Csv) {
                std::fprintf(out, "%zu,%s,%s,%s,%s,%s,%s,%u,%u,%u,%" PRIu64 "\n", bi,
                             csv3(v(e.start)).c_str(), csv3(v(e.dir)).c_str(), f9(e.length).c_str(),
                             csv3(v(e.power)).c_str(), csv3(v(e.sigma_s)).c_str(), csv3(v(e.sigma_t)).c_str(),
                             e.depth, e.flags, e.medium, b.paths);
            } else {
                std::fprintf(out,
                             "%s\n{\"start\":%s,\"dir\":%s,\"length\":%s,\"power\":%s,\"sigma_s\":%s,"
                             "\"sigma_t\":%s,\"depth\":%u,\"flags\":%u,\"medium\":%u}",
                             first ? "" : ",", vec_json(v(e.start)).c_str(), vec_json(v(e.dir)).c_str(),
                             f9(e.length).c_str(), vec_json(v(e.power)).c_str(),
                             vec_json(v(e.sigma_s)).c_str(), vec_json(v(e.sigma_t)).c_str(), e.depth, e.flags,
                             e.medium);
                first = false;
            }
        }
        if (fmt == DumpFormat::Json) std::fprintf(out, "]}");
    }
    if (fmt == DumpFormat::Json) std::fprintf(out, "]}\n");
}

void dump_gaussians(const std::string &kind, const Metadata &meta, const std::vector<Gaussian> &gs,
                    DumpFormat fmt, uint64_t limit, FILE *out) {
    uint64_t n = limit ? std::min<uint64_t>(limit, gs.size()) : gs.size();
    if (fmt == DumpFormat::Csv) {
        std::fprintf(out, "%s\n", kGaussCsvHeader);
        for (uint64_t i = 0; i < n; ++i) std::fprintf(out, "%s\n", gaussian_csv(gs[i]).c_str());
        return;
    }
    std::fprintf(out, "{\"kind\":%s,\"metadata\":%s,\"components\":[", jstr(kind).c_str(),
                 meta_json(meta).c_str());
    for (uint64_t i = 0; i < n; ++i)
        std::fprintf(out, "%s\n{%s}", i ? "," : "", gaussian_json(gs[i]).c_str());
    std::fprintf(out, "]}\n");
}

void dump_tree(const GmmTree &t, DumpFormat fmt, uint64_t limit, FILE *out) {
    uint64_t n = limit ? std::min<uint64_t>(limit, t.nodes.size()) : t.nodes.size();
    if (fmt == DumpFormat::Csv) {
        std::fprintf(
            out, "node,%s,box_min_x,box_min_y,box_min_z,box_max_x,box_max_y,box_max_z,left,right,parent\n",
            kGaussCsvHeader);
        for (uint64_t i = 0; i < n; ++i) {
            const TreeNode &d = t.nodes[i];
            std::fprintf(out, "%" PRIu64 ",%s,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%s,%s,%s\n", i,
                         gaussian_csv(d.g).c_str(), d.box_min.x, d.box_min.y, d.box_min.z, d.box_max.x,
                         d.box_max.y, d.box_max.z, link(d.left).c_str(), link(d.right).c_str(),
                         link(d.parent).c_str());
        }
        return;
    }
    std::fprintf(out, "{\"kind\":\"gmm-tree\",\"metadata\":%s,\"leaf_count\":%u,\"nodes\":[",
                 meta_json(t.meta).c_str(), t.leaf_count);
    for (uint64_t i = 0; i < n; ++i) {
        const TreeNode &d = t.nodes[i];
        std::fprintf(out, "%s\n{%s,\"box_min\":%s,\"box_max\":%s,\"left\":%s,\"right\":%s,\"parent\":%s}",
                     i ? "," : "", gaussian_json(d.g).c_str(), vec_json(glm::dvec3(d.box_min)).c_str(),
                     vec_json(glm::dvec3(d.box_max)).c_str(), link(d.left).c_str(), link(d.right).c_str(),
                     link(d.parent).c_str());
    }
    std::fprintf(out, "]}\n");
}

FileKind require_kind(InputStream &in) {
    return open_any(in, {FileKind::Photons, FileKind::Gmm, FileKind::GmmTree, FileKind::Beams});
}

}  // namespace

void print_summary(const std::string &path, FILE *out) {
    InputStream in(path);
    switch (require_kind(in)) {
    case FileKind::Photons: summary_photons(in, path, out); break;
    case FileKind::Beams: summary_beams(in, path, out); break;
    case FileKind::Gmm: summary_gmm(in, path, out); break;
    default: summary_tree(in, path, out); break;
    }
}

namespace {
// "PATH: FAULT: problem", the file named once although the reader's message names it too.
std::string fault_line(const std::string &path, Fault fault, std::string what) {
    const std::string prefix = (path == "-" ? "(stdin)" : path) + ": ";
    if (what.compare(0, prefix.size(), prefix) == 0) what.erase(0, prefix.size());
    return prefix + fault_name(fault) + ": " + what;
}
}  // namespace

int validate_file(const std::string &path, std::string &message) {
    try {
        InputStream in(path);
        FileKind k = require_kind(in);
        switch (k) {
        case FileKind::Gmm: read_gmm(in); break;
        case FileKind::GmmTree: read_gmm_tree(in); break;
        case FileKind::Beams: read_beams(in); break;
        default: read_photons(in); break;
        }
        message = (path == "-" ? "(stdin)" : path) + ": ok (" + kind_name(k) + ")";
        return 0;
    } catch (const FormatError &e) {
        message = fault_line(path, e.fault, e.what());
        return int(e.fault);
    } catch (const Error &e) {
        message = fault_line(path, Fault::Io, e.what());
        return int(Fault::Io);
    }
}

void dump_file(const std::string &path, DumpFormat fmt, uint64_t limit, FILE *out) {
    InputStream in(path);
    switch (require_kind(in)) {
    case FileKind::Photons: dump_photons(in, fmt, limit, out); break;
    case FileKind::Beams: dump_beams(in, fmt, limit, out); break;
    case FileKind::Gmm: {
        Gmm g = read_gmm(in);
        dump_gaussians("gmm", g.meta, g.components, fmt, limit, out);
        break;
    }
    default: dump_tree(read_gmm_tree(in), fmt, limit, out); break;
    }
}

void export_ply(const std::string &path, const std::string &ply_path, PlyFrame frame) {
    InputStream in(path);
    // No PLY form for beams: a point cloud would misstate segments.
    FileKind kind = open_any(in, {FileKind::Photons, FileKind::Gmm, FileKind::GmmTree});
    if (frame == PlyFrame::Auto) frame = kind == FileKind::Photons ? PlyFrame::YUp : PlyFrame::YDown;
    switch (kind) {
    case FileKind::Photons: {
        PhotonSet s = read_photons(in);
        write_photon_ply(ply_path, s.photons, s.flux_scale(), frame);
        break;
    }
    case FileKind::Gmm: write_gmm_ply(ply_path, read_gmm(in).components, frame); break;
    default: write_gmm_ply(ply_path, tree_leaves(read_gmm_tree(in)), frame); break;
    }
}

}  // namespace vp
