#include "render/bre.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include <tbb/parallel_for.h>

#include "util/error.h"
#include "util/fast_exp.h"
#include "util/huge_pages.h"
#include "scene/medium.h"
#include "util/progress.h"

namespace vp {

BeamRadianceEstimate::BeamRadianceEstimate(const PhotonSet &set, const BreOptions &opt,
                                           const std::function<void(uint64_t, uint64_t)> &progress) {
    std::vector<glm::vec3> pts;
    std::vector<uint32_t> src;
    reserve_huge(pts, set.photons.size());
    reserve_huge(src, set.photons.size());
    for (size_t i = 0; i < set.photons.size(); ++i)
        if (!(set.photons[i].flags & kPhotonSurface)) {
            pts.push_back(set.photons[i].pos);
            src.push_back(uint32_t(i));
        }
    if (pts.size() > 0xFFFFFFF0u) fail("too many photons for the BRE (%zu)", pts.size());
    kd_ = PointKdTree(pts, 4);
    const size_t n = pts.size();
    assign_huge(pos_, n);
    assign_huge(power_, n);
    assign_huge(radius_, n);
    if (opt.directions) assign_huge(dir_, n);
    const float scale = float(set.flux_scale());
    for (size_t i = 0; i < n; ++i) {
        const Photon &p = set.photons[src[kd_.order()[i]]];
        pos_[i] = p.pos;
        power_[i] = p.power * scale;
        if (opt.directions) dir_[i] = p.dir;
    }
    if (n == 0) return;
    const uint32_t k = std::max<uint32_t>(1, opt.lookup);
    const uint32_t kr = std::max<uint32_t>(1, uint32_t(std::sqrt(double(k))));
    const double factor = double(k) / double(kr);
    const double grow = opt.radius == BreRadius::Mitsuba ? std::sqrt(factor) : std::cbrt(factor);
    std::atomic<uint64_t> done{0};
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t> &r) {
        std::vector<PointKdTree::Neighbour> nb;
        for (size_t i = r.begin(); i != r.end(); ++i) {
            kd_.knn(pos_[i], kr, nb);  // includes the photon itself, as Mitsuba's lookup does
            double r2 = nb.empty() ? 0.0 : double(nb.back().dist2);
            radius_[i] = float(std::sqrt(r2) * grow * opt.radius_scale);
        }
        uint64_t d = done.fetch_add(r.size()) + r.size();
        if (progress) progress(d, n);
    });
    // Boxes of the photon spheres, bottom-up (children follow their parent in node order).
    const auto &nodes = kd_.nodes();
    assign_huge(boxes_, nodes.size());
    for (size_t j = nodes.size(); j-- > 0;) {
        const auto &nd = nodes[j];
        Box b{glm::vec3(std::numeric_limits<float>::infinity()),
              glm::vec3(-std::numeric_limits<float>::infinity())};
        if (nd.is_leaf()) {
            for (uint32_t i = nd.begin; i < nd.end; ++i) {
                b.lo = glm::min(b.lo, pos_[i] - glm::vec3(radius_[i]));
                b.hi = glm::max(b.hi, pos_[i] + glm::vec3(radius_[i]));
            }
        } else {
            b.lo = glm::min(boxes_[nd.left].lo, boxes_[nd.right].lo);
            b.hi = glm::max(boxes_[nd.left].hi, boxes_[nd.right].hi);
        }
        boxes_[j] = b;
    }
}

glm::dvec3 BeamRadianceEstimate::radiance(const MediumSegment &s, EstimatorStats &stats) const {
    glm::dvec3 l(0.0);
    if (pos_.empty()) return l;
    const auto &nodes = kd_.nodes();
    const glm::vec3 o(s.o), d(s.d);
    const glm::vec3 inv(1.f / d.x, 1.f / d.y, 1.f / d.z);
    const float tmax = float(std::min(s.length, 3e38));
    const bool grey = s.sigma_t.x == s.sigma_t.y && s.sigma_t.y == s.sigma_t.z;
    const bool hg = s.g != 0;
    if (hg && dir_.empty()) fail("the BRE of an anisotropic medium needs photon directions (BreOptions)");
    uint32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const auto &nd = nodes[stack[--sp]];
        const Box &b = boxes_[&nd - nodes.data()];
        ++stats.nodes;
        // Slab test in float; zero direction components give +-inf slabs, and an origin on
        // a slab plane (0 * inf) is resolved by the NaN-ignoring min/max order below.
        float tn = 0.f, tf = tmax;
        bool hit = true;
        for (int a = 0; a < 3 && hit; ++a) {
            float ta = (b.lo[a] - o[a]) * inv[a], tb = (b.hi[a] - o[a]) * inv[a];
            if (ta > tb) std::swap(ta, tb);
            tn = ta > tn ? ta : tn;
            tf = tb < tf ? tb : tf;
            hit = tn <= tf;
        }
        if (!hit) continue;
        if (!nd.is_leaf()) {
            stack[sp++] = nd.right;
            stack[sp++] = nd.left;
            continue;
        }
        for (uint32_t i = nd.begin; i < nd.end; ++i) {
            glm::vec3 oc = pos_[i] - o;
            float tp = glm::dot(oc, d);
            if (tp < 0.f || tp > tmax) continue;
            glm::vec3 off = oc - tp * d;
            float d2 = glm::dot(off, off), r2 = radius_[i] * radius_[i];
            if (!(d2 < r2)) continue;
            ++stats.integrals;
            double w = biweight_2d(double(d2) / double(r2)) / double(r2);
            glm::dvec3 tr;
            // exp_nonpositive as the GMM's integrals have it (tp >= 0): the baseline gets the
            // same arithmetic.
            if (grey) {
                tr = glm::dvec3(exp_nonpositive(-s.sigma_t.x * double(tp)));
            } else {
                for (int c = 0; c < 3; ++c) tr[c] = exp_nonpositive(-s.sigma_t[c] * double(tp));
            }
            // A photon arrived travelling along dir_[i]; the eye sees what leaves along -d.
            const double f = hg ? hg_phase(s.g, -double(glm::dot(dir_[i], d))) : kIsotropicPhase;
            l += tr * glm::dvec3(power_[i]) * (f * w);
        }
    }
    return l;
}

}  // namespace vp
