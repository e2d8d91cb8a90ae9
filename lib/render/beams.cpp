#include "render/beams.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include "scene/medium.h"
#include "util/error.h"
#include "util/kdtree.h"

namespace vp {

PhotonBeams::PhotonBeams(const BeamSet &set, const BeamOptions &opt) {
    const float scale = float(set.flux_scale());
    for (const Beam &b : set.beams)
        if (b.length > 0 && (b.power.x > 0 || b.power.y > 0 || b.power.z > 0)) {
            beams_.push_back(b);
            beams_.back().power *= scale;
        }
    const size_t n = beams_.size();
    if (n > 0x0FFFFFFFu) fail("too many beams (%zu)", n);
    for (size_t i = 0; i < n; ++i) {
        const Beam &b = beams_[i];
        if (!(b.flags & kBeamGrid)) continue;
        const Medium *m = opt.media && b.medium < opt.media->size() ? &(*opt.media)[b.medium] : nullptr;
        if (!m || !m->grid)
            fail(
                "beam %zu was drawn in a grid medium, but the scene's medium %u is %s (beams of another "
                "scene?)",
                i, b.medium,
                !opt.media ? "unknown"
                : !m       ? "missing"
                           : "not a grid");
        if (grid_.empty()) grid_.assign(n, nullptr);
        grid_[i] = m->grid.get();
    }
    radius_.assign(n, float(opt.radius * opt.radius_scale));
    if (n == 0) return;
    if (!(opt.radius > 0)) {
        // Midpoints, not starts: every beam leaving a point light starts at the same place.
        std::vector<glm::vec3> mids(n);
        for (size_t i = 0; i < n; ++i) mids[i] = beams_[i].start + 0.5f * beams_[i].length * beams_[i].dir;
        PointKdTree kd(mids, 8);
        const uint32_t k = std::max<uint32_t>(2, opt.lookup);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t> &r) {
            std::vector<PointKdTree::Neighbour> nb;
            for (size_t i = r.begin(); i != r.end(); ++i) {
                kd.knn(mids[i], k, nb);
                radius_[i] = float(std::sqrt(double(nb.back().dist2)) * opt.radius_scale);
            }
        });
    }
    for (uint32_t i = 0; i < n; ++i) {
        const Beam &b = beams_[i];
        const float r = radius_[i];
        if (!(r > 0)) continue;  // coincident starts: nothing to blur over
        const double piece = std::max(1e-30, opt.piece_radii * r);
        const uint32_t pieces = uint32_t(std::min(256.0, std::ceil(double(b.length) / piece)));
        const DensityGrid *g = grid_.empty() ? nullptr : grid_[i];
        const bool chromatic = g && !(b.sigma_t.x == b.sigma_t.y && b.sigma_t.y == b.sigma_t.z);
        double tau = 0;
        float prev = 0.f;
        for (uint32_t p = 0; p < std::max<uint32_t>(1, pieces); ++p) {
            Item it;
            it.beam = i;
            it.start = b.start;
            it.dir = b.dir;
            it.s0 = pieces > 1 ? b.length * float(p) / float(pieces) : 0.f;
            it.s1 = pieces > 1 && p + 1 < pieces ? b.length * float(p + 1) / float(pieces) : b.length;
            // A query then walks the grid from its piece's start only.
            if (chromatic) tau += g->optical_depth(glm::dvec3(b.start), glm::dvec3(b.dir), prev, it.s0);
            prev = it.s0;
            it.tau0 = float(tau);
            glm::vec3 a = b.start + it.s0 * b.dir, e = b.start + it.s1 * b.dir;
            it.lo = glm::min(a, e) - glm::vec3(r);
            it.hi = glm::max(a, e) + glm::vec3(r);
            items_.push_back(it);
        }
    }
    if (!items_.empty()) build(0, uint32_t(items_.size()));
}

double PhotonBeams::mean_radius() const {
    double s = 0;
    for (float r : radius_) s += r;
    return radius_.empty() ? 0.0 : s / double(radius_.size());
}

// Median split of the piece centres on the widest axis; deterministic (nth_element with a
// total order on centre then index).
uint32_t PhotonBeams::build(uint32_t begin, uint32_t end) {
    const uint32_t me = uint32_t(nodes_.size());
    nodes_.push_back({});
    Node nd;
    nd.lo = glm::vec3(std::numeric_limits<float>::infinity());
    nd.hi = -nd.lo;
    glm::vec3 clo = nd.lo, chi = nd.hi;
    for (uint32_t i = begin; i < end; ++i) {
        nd.lo = glm::min(nd.lo, items_[i].lo);
        nd.hi = glm::max(nd.hi, items_[i].hi);
        glm::vec3 c = 0.5f * (items_[i].lo + items_[i].hi);
        clo = glm::min(clo, c);
        chi = glm::max(chi, c);
    }
    if (end - begin <= 4) {
        nd.first = begin;
        nd.count = end - begin;
        nodes_[me] = nd;
        return me;
    }
    glm::vec3 ext = chi - clo;
    int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
    uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(items_.begin() + begin, items_.begin() + mid, items_.begin() + end,
                     [axis](const Item &a, const Item &b) {
                         float ca = a.lo[axis] + a.hi[axis], cb = b.lo[axis] + b.hi[axis];
                         return ca < cb ||
                                (ca == cb && (a.beam < b.beam || (a.beam == b.beam && a.s0 < b.s0)));
                     });
    build(begin, mid);
    nd.first = build(mid, end);
    nd.count = 0;
    nodes_[me] = nd;
    return me;
}

// Every beam within its radius of the eye ray o + t d, t in [0, length]: l += its contribution
// times eye(t), the eye ray's transmittance to t, where eye(t, te) returns true.
template <class Eye>
void PhotonBeams::gather(const glm::dvec3 &eo, const glm::dvec3 &ed, double length, double g, Eye &&eye,
                         EstimatorStats &stats, glm::dvec3 &l) const {
    if (nodes_.empty()) return;
    const glm::vec3 o(eo), d(ed);
    const glm::vec3 inv(1.f / d.x, 1.f / d.y, 1.f / d.z);
    const float tmax = float(std::min(length, 3e38));
    uint32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const uint32_t ni = stack[--sp];
        const Node &nd = nodes_[ni];
        ++stats.nodes;
        // The slab test of the BRE: zero direction components give +-inf slabs.
        float tn = 0.f, tf = tmax;
        bool hit = true;
        for (int a = 0; a < 3 && hit; ++a) {
            float ta = (nd.lo[a] - o[a]) * inv[a], tb = (nd.hi[a] - o[a]) * inv[a];
            if (ta > tb) std::swap(ta, tb);
            tn = ta > tn ? ta : tn;
            tf = tb < tf ? tb : tf;
            hit = tn <= tf;
        }
        if (!hit) continue;
        if (nd.count == 0) {
            stack[sp++] = nd.first;
            stack[sp++] = ni + 1;
            continue;
        }
        for (uint32_t k = nd.first; k < nd.first + nd.count; ++k) {
            const Item &it = items_[k];
            const glm::dvec3 db(it.dir), w0 = eo - glm::dvec3(it.start);
            const double c = glm::dot(ed, db), sin2 = 1 - c * c;
            // Nearly parallel lines have no well-defined closest point; their share of the
            // eye ray's directions is negligible (a documented, tiny bias).
            if (sin2 < 1e-8) continue;
            const double de = glm::dot(ed, w0), eb = glm::dot(db, w0);
            const double t = (c * eb - de) / sin2, sb = (eb - c * de) / sin2;
            if (t < 0 || t > length || sb < it.s0 || sb >= it.s1) continue;
            const glm::dvec3 gap = w0 + t * ed - sb * db;
            const double r = radius_[it.beam], u2 = glm::dot(gap, gap);
            if (!(u2 < r * r)) continue;
            glm::dvec3 te;
            if (!eye(t, te)) continue;
            const Beam &b = beams_[it.beam];
            ++stats.integrals;
            // The beam's light travels along db and leaves toward the eye along -ed.
            const double k1 = biweight_1d(std::sqrt(u2) / r) / r *
                              (g != 0 ? hg_phase(g, -c) : kIsotropicPhase) / std::sqrt(sin2);
            const glm::dvec3 pw(b.power), st(b.sigma_t);
            const DensityGrid *grid = grid_.empty() ? nullptr : grid_[it.beam];
            if (grid) {
                const glm::dvec3 sb0(b.start);
                const double rho = grid->density(sb0 + sb * db);
                if (!(rho > 0)) continue;
                glm::dvec3 w(1.0);
                if (!(st.x == st.y && st.y == st.z)) {
                    const double tau = it.tau0 + grid->optical_depth(sb0, db, it.s0, sb);
                    w = glm::exp(-(st - (st.x + st.y + st.z) / 3) * tau);
                }
                l += k1 * rho * glm::dvec3(b.sigma_s) * pw * w * te;
                continue;
            }
            const glm::dvec3 tb = glm::exp(-st * sb);
            // P(length > sb): the tracer's mixture of the channels, weighted by the power.
            const double psum = pw.x + pw.y + pw.z;
            const double pass = glm::dot(pw, tb) / psum;
            if (!(pass > 0)) continue;
            l += k1 * glm::dvec3(b.sigma_s) * pw * tb / pass * te;
        }
    }
}

glm::dvec3 PhotonBeams::radiance(const MediumSegment &s, EstimatorStats &stats) const {
    glm::dvec3 l(0.0);
    gather(
        s.o, s.d, s.length, s.g,
        [&](double t, glm::dvec3 &te) {
            te = glm::exp(-s.sigma_t * t);
            return true;
        },
        stats, l);
    return l;
}

// One BVH walk along the whole run instead of one per piece: a grid's pieces are a couple of
// lattice cells long, far shorter than the beams' boxes, so per-piece walks revisit the same
// nodes tens of times.
uint64_t PhotonBeams::add_pieces(const MediumSegment &ray, const std::vector<MediumPiece> &pieces,
                                 glm::dvec3 &throughput, glm::dvec3 &out, EstimatorStats &stats) const {
    // Pieces after the throughput drops to 0 are not queried.
    thread_local std::vector<glm::dvec3> before;  // reused: no heap allocation per eye ray
    const size_t n = throughputs_before(pieces, throughput, before);
    if (n == 0) return 0;
    gather(
        ray.o, ray.d, pieces[n - 1].t1, ray.g,
        [&](double t, glm::dvec3 &te) {
            // The piece holding t; between pieces the density is 0: nothing scatters there.
            const auto it = std::upper_bound(pieces.begin(), pieces.begin() + long(n), t,
                                             [](double v, const MediumPiece &p) { return v < p.t0; });
            if (it == pieces.begin()) return false;
            const MediumPiece &p = *(it - 1);
            if (t > p.t1) return false;
            te = before[size_t(it - 1 - pieces.begin())] * glm::exp(-p.sigma_t * (t - p.t0));
            return true;
        },
        stats, out);
    return n;
}

}  // namespace vp
