#include "lod.h"

#include <algorithm>
#include <cmath>

#include "error.h"

namespace vp {

namespace {
constexpr double kPhase = 1.0 / (4 * M_PI);

}  // namespace

PreparedGaussian prepare_gaussian(const Gaussian &g, size_t index) {
    PreparedGaussian p;
    if (!p.rg.prepare(g.mean, g.cov)) fail("component %zu: covariance is not positive definite", index);
    p.power = g.power;
    return p;
}

dvec3 gaussian_segment_radiance(const PreparedGaussian &g, const MediumSegment &s) {
    RayQuadratic q = ray_quadratic(g.rg, s.o, s.d);
    return kPhase * g.power * segment_integral_rgb(g.rg, q, s.sigma_t, 0.0, s.length);
}

bool intersect_box(const dvec3 &lo, const dvec3 &hi, const dvec3 &o, const dvec3 &d, double t0,
                   double t1, double &tn, double &tf) {
    tn = t0;
    tf = t1;
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0) {
            if (o[a] < lo[a] || o[a] > hi[a]) return false;
            continue;
        }
        double inv = 1.0 / d[a];
        double ta = (lo[a] - o[a]) * inv, tb = (hi[a] - o[a]) * inv;
        if (ta > tb) std::swap(ta, tb);
        tn = std::max(tn, ta);
        tf = std::min(tf, tb);
        if (tn > tf) return false;
    }
    return true;
}

BruteForceGmm::BruteForceGmm(const std::vector<Gaussian> &components) {
    g_.reserve(components.size());
    for (size_t i = 0; i < components.size(); ++i) g_.push_back(prepare_gaussian(components[i], i));
}

dvec3 BruteForceGmm::radiance(const MediumSegment &s, EstimatorStats &stats) const {
    dvec3 l(0.0);
    for (const auto &g : g_) l += gaussian_segment_radiance(g, s);
    stats.integrals += g_.size();
    return l;
}

LodTree::LodTree(const GmmTree &tree, const LodOptions &opt) : leaves_(tree.leaf_count), opt_(opt) {
    check_tree_structure(tree, "tree");
    nodes_.resize(tree.nodes.size());
    std::vector<uint32_t> depth(tree.nodes.size(), 1);
    for (size_t i = tree.nodes.size(); i-- > 0;) {
        const TreeNode &t = tree.nodes[i];
        Node &n = nodes_[i];
        n.g = prepare_gaussian(t.g, i);
        n.lo = dvec3(t.box_min);
        n.hi = dvec3(t.box_max);
        // RMS distance of the node's distribution from its mean: the size of the detail
        // that the node's single Gaussian stands in for.
        n.radius2 = t.g.cov.trace();
        n.left = t.left;
        n.right = t.right;
        if (t.parent != kNoNode) depth[i] = depth[t.parent] + 1;
        depth_ = std::max(depth_, depth[i]);
    }
}

dvec3 LodTree::radiance(const MediumSegment &s, EstimatorStats &stats) const {
    dvec3 l(0.0);
    if (nodes_.empty()) return l;
    if (!opt_.enabled) {
        for (uint32_t i = 0; i < leaves_; ++i) l += gaussian_segment_radiance(nodes_[i].g, s);
        stats.integrals += leaves_;
        return l;
    }
    thread_local std::vector<uint32_t> stack;
    stack.clear();
    stack.push_back(uint32_t(nodes_.size() - 1));
    const double min_solid = opt_.kappa * opt_.pixel_solid_angle;
    const double sigma_min = std::min(s.sigma_t.x, std::min(s.sigma_t.y, s.sigma_t.z));
    while (!stack.empty()) {
        const Node &n = nodes_[stack.back()];
        stack.pop_back();
        ++stats.nodes;
        double tn = 0, tf = s.length;
        if (opt_.use_boxes && !intersect_box(n.lo, n.hi, s.o, s.d, 0.0, s.length, tn, tf)) continue;
        bool accept = n.left == kNoNode;
        if (!accept && min_solid > 0) {
            double dist = s.distance + tn;
            double omega = M_PI * n.radius2 / std::max(dist * dist, n.radius2);
            accept = omega < min_solid;
        }
        if (!accept && opt_.tau_t > 0) accept = s.throughput * std::exp(-sigma_min * tn) < opt_.tau_t;
        if (accept) {
            l += gaussian_segment_radiance(n.g, s);
            ++stats.integrals;
        } else {
            stack.push_back(n.right);
            stack.push_back(n.left);
        }
    }
    return l;
}

}  // namespace vp
