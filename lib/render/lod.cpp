#include "render/lod.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "util/error.h"
#include "scene/medium.h"

namespace vp {

PreparedGaussian prepare_gaussian(const Gaussian &g, size_t index) {
    PreparedGaussian p;
    if (!p.rg.prepare(g.mean, g.cov)) fail("component %zu: covariance is not positive definite", index);
    p.power = g.power;
    p.lobe = prepare_hg_lobe(g.lobe);
    p.direct_lobe = prepare_hg_lobe(g.direct_lobe);
    p.direct = g.direct;
    return p;
}

glm::dvec3 gaussian_segment_radiance(const PreparedGaussian &g, const MediumSegment &s) {
    RayQuadratic q = ray_quadratic(g.rg, s.o, s.d);
    // Isotropic media skip the lobe altogether, so their renders stay what they were.
    const double f = s.g == 0 ? kIsotropicPhase : lobes_phase(s.g, g.direct, g.direct_lobe, g.lobe, -s.d);
    return f * g.power * segment_integral_rgb(g.rg, q, s.sigma_t, 0.0, s.length);
}

BruteForceGmm::BruteForceGmm(const std::vector<Gaussian> &components, std::string name)
    : name_(std::move(name)) {
    g_.reserve(components.size());
    for (size_t i = 0; i < components.size(); ++i) g_.push_back(prepare_gaussian(components[i], i));
}

glm::dvec3 BruteForceGmm::radiance(const MediumSegment &s, EstimatorStats &stats) const {
    glm::dvec3 l(0.0);
    for (const auto &g : g_) l += gaussian_segment_radiance(g, s);
    stats.integrals += g_.size();
    return l;
}

LodTree::LodTree(const GmmTree &tree, const LodOptions &opt) : opt_(opt) {
    check_tree_structure(tree, "tree");
    nodes_.resize(tree.nodes.size());
    gauss_.resize(tree.nodes.size());
    for (size_t i = 0; i < tree.nodes.size(); ++i) {  // children before parents
        const TreeNode &t = tree.nodes[i];
        Node &n = nodes_[i];
        gauss_[i] = prepare_gaussian(t.g, i);
        // Traversal culls with the union of the leaves' boxes: a ray missing it gets less
        // than the threshold from every leaf, which is what the node stands for. (The file's
        // inner boxes also hold the node's own, wider Gaussian.)
        for (int a = 0; a < 3; ++a) {
            n.lo[a] = t.box_min[a];
            n.hi[a] = t.box_max[a];
        }
        if (!t.is_leaf())
            for (int a = 0; a < 3; ++a) {
                n.lo[a] = std::min(nodes_[t.left].lo[a], nodes_[t.right].lo[a]);
                n.hi[a] = std::max(nodes_[t.left].hi[a], nodes_[t.right].hi[a]);
            }
        // RMS distance of the node's distribution from its mean: the size of the detail
        // that the node's single Gaussian stands in for.
        n.radius2 = float(t.g.cov.trace());
        n.left = t.left;
        n.right = t.right;
    }
}

glm::dvec3 LodTree::radiance(const MediumSegment &s, EstimatorStats &stats) const {
    glm::dvec3 l(0.0);
    if (nodes_.empty()) return l;
    thread_local std::vector<uint32_t> stack;
    stack.clear();
    stack.push_back(uint32_t(nodes_.size() - 1));
    const double min_solid = opt_.kappa * opt_.pixel_solid_angle;
    // Criterion 3 as a distance: throughput * exp(-sigma_min t) < tau  <=>  t > t_tau.
    const double sigma_min = std::min(s.sigma_t.x, std::min(s.sigma_t.y, s.sigma_t.z));
    double t_tau = std::numeric_limits<double>::infinity();
    if (opt_.tau_t > 0 && sigma_min > 0) t_tau = std::log(s.throughput / opt_.tau_t) / sigma_min;
    if (opt_.tau_t > 0 && !(s.throughput >= opt_.tau_t)) t_tau = -1;  // already attenuated
    // Slab test in float with precomputed reciprocals; an axis-parallel ray gives +-inf
    // slabs, and 0 * inf (origin on a slab plane) is a NaN that the comparisons ignore.
    const float ox = float(s.o.x), oy = float(s.o.y), oz = float(s.o.z);
    const float ix = float(1.0 / s.d.x), iy = float(1.0 / s.d.y), iz = float(1.0 / s.d.z);
    const float seg_end = float(std::min(s.length, 3e38));
    while (!stack.empty()) {
        const uint32_t id = stack.back();
        stack.pop_back();
        const Node &n = nodes_[id];
        ++stats.nodes;
        float tn = 0.f;
        if (opt_.use_boxes) {
            float tf = seg_end;
            float a = (n.lo[0] - ox) * ix, b = (n.hi[0] - ox) * ix;
            tn = std::max(tn, std::min(a, b));
            tf = std::min(tf, std::max(a, b));
            a = (n.lo[1] - oy) * iy, b = (n.hi[1] - oy) * iy;
            tn = std::max(tn, std::min(a, b));
            tf = std::min(tf, std::max(a, b));
            a = (n.lo[2] - oz) * iz, b = (n.hi[2] - oz) * iz;
            tn = std::max(tn, std::min(a, b));
            tf = std::min(tf, std::max(a, b));
            // Float rounding of the slabs must not cull a box the ray grazes: a relative
            // tolerance keeps the test conservative.
            if (tn > tf * (1 + 1e-6f) + 1e-6f) continue;
        }
        bool accept = n.left == kNoNode;
        if (!accept && min_solid > 0) {
            double dist = s.distance + double(tn);
            double r2 = double(n.radius2);
            accept = M_PI * r2 < min_solid * std::max(dist * dist, r2);
        }
        if (!accept) accept = double(tn) > t_tau;
        if (accept) {
            l += gaussian_segment_radiance(gauss_[id], s);
            ++stats.integrals;
        } else {
            stack.push_back(n.right);
            stack.push_back(n.left);
        }
    }
    return l;
}

}  // namespace vp
