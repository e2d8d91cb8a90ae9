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

namespace {
// The phase toward the eye, averaged over the Gaussian's lobes. Isotropic media skip the lobe
// altogether, so their renders stay what they were.
double gaussian_phase(const PreparedGaussian &g, const MediumSegment &s) {
    return s.g == 0 ? kIsotropicPhase : lobes_phase(s.g, g.direct, g.direct_lobe, g.lobe, -s.d);
}
}  // namespace

glm::dvec3 gaussian_segment_radiance(const PreparedGaussian &g, const MediumSegment &s) {
    RayQuadratic q = ray_quadratic(g.rg, s.o, s.d);
    return gaussian_phase(g, s) * g.power * segment_integral_rgb(g.rg, q, s.sigma_t, 0.0, s.length);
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

inline bool LodTree::box_span(const Node &n, const float o[3], const float inv[3], float end, float &tn,
                              float &tf) const {
    tn = 0.f;
    tf = end;
    if (!opt_.use_boxes) return true;
#pragma GCC unroll 3  // -O2 keeps the three steps a loop, in the traversal's inner step
    // Slab test in float with precomputed reciprocals; an axis-parallel ray gives +-inf
    // slabs, and 0 * inf (origin on a slab plane) is a NaN that the comparisons ignore.
    for (int k = 0; k < 3; ++k) {
        const float a = (n.lo[k] - o[k]) * inv[k], b = (n.hi[k] - o[k]) * inv[k];
        tn = std::max(tn, std::min(a, b));
        tf = std::min(tf, std::max(a, b));
    }
    // Float rounding of the slabs must not cull a box the ray grazes: a relative tolerance
    // keeps the test conservative.
    return !(tn > tf * (1 + 1e-6f) + 1e-6f);
}

// Criteria 1 and 2 (docs/method.md §11.3): a leaf, or a node that looks smaller than
// kappa pixels from `distance` (the eye's distance to its box entry). Criterion 3, the
// throughput there, is the caller's.
bool LodTree::accept(const Node &n, double distance, double min_solid) const {
    if (n.leaf()) return true;
    if (!(min_solid > 0) || !(distance >= 0)) return false;  // off, or the footprint unknown
    const double r2 = double(n.radius2);
    return M_PI * r2 < min_solid * std::max(distance * distance, r2);
}

LodTree::LodTree(const GmmTree &tree, const LodOptions &opt) : opt_(opt) {
    check_tree_structure(tree, "tree");
    if (tree.nodes.empty()) return;
    // Depth first from the root (the last node), left before right: the order the traversal
    // visits them in. A node's subtree takes the indices after its own, the left one first.
    const size_t n = tree.nodes.size();
    std::vector<uint32_t> size(n, 1), at(n), height(n, 1);
    for (size_t i = 0; i < n; ++i)
        if (const TreeNode &t = tree.nodes[i]; !t.is_leaf()) {
            size[i] += size[t.left] + size[t.right];
            height[i] += std::max(height[t.left], height[t.right]);
        }
    height_ = height[n - 1];
    at[n - 1] = 0;
    for (size_t i = n; i-- > 0;)  // parents before children
        if (!tree.nodes[i].is_leaf()) {
            at[tree.nodes[i].left] = at[i] + 1;
            at[tree.nodes[i].right] = at[i] + 1 + size[tree.nodes[i].left];
        }
    nodes_.resize(n);
    gauss_.resize(n);
    // In the file's order, children before parents: an error names the file's index, and a
    // node's children are in place when it is reached.
    for (size_t i = 0; i < n; ++i) {
        const TreeNode &t = tree.nodes[i];
        gauss_[at[i]] = prepare_gaussian(t.g, i);
        Node &d = nodes_[at[i]];
        // Traversal culls with the union of the leaves' boxes: a ray missing it gets less than
        // the threshold from every leaf, which is what the node stands for. (The file's inner
        // boxes also hold the node's own, wider Gaussian.)
        for (int a = 0; a < 3; ++a) {
            d.lo[a] =
                t.is_leaf() ? t.box_min[a] : std::min(nodes_[at[t.left]].lo[a], nodes_[at[t.right]].lo[a]);
            d.hi[a] =
                t.is_leaf() ? t.box_max[a] : std::max(nodes_[at[t.left]].hi[a], nodes_[at[t.right]].hi[a]);
        }
        // RMS distance of the node's distribution from its mean: the size of the detail
        // that the node's single Gaussian stands in for.
        d.radius2 = float(t.g.cov.trace());
        d.right = t.is_leaf() ? kNoNode : at[t.right];
    }
}

template <class Visit>
uint64_t LodTree::walk(const glm::dvec3 &origin, const glm::dvec3 &dir, float end, Visit &&visit) const {
    const float o[3] = {float(origin.x), float(origin.y), float(origin.z)};
    const float inv[3] = {float(1.0 / dir.x), float(1.0 / dir.y), float(1.0 / dir.z)};
    // At most height_ right children wait at once; a raw array and a local count stay in
    // registers across the integrals' calls, where a vector's ends would not.
    thread_local std::vector<uint32_t> stack_store;
    if (stack_store.size() < height_) stack_store.resize(height_);
    uint32_t *const stack = stack_store.data();
    size_t pending = 0;
    uint64_t visited = 0;
    // The left child is visited next and is the next node: only right children wait.
    uint32_t id = 0;
    for (;;) {
        const Node &n = nodes_[id];
        ++visited;
        float tn, tf;
        if (box_span(n, o, inv, end, tn, tf) && visit(id, n, tn, tf)) {
            stack[pending++] = n.right;
            ++id;
            continue;
        }
        if (pending == 0) break;
        id = stack[--pending];
    }
    return visited;
}

double LodTree::log_margin(double throughput) const {
    return opt_.tau_t > 0 ? std::log(throughput / opt_.tau_t) : std::numeric_limits<double>::infinity();
}

glm::dvec3 LodTree::radiance(const MediumSegment &s, EstimatorStats &stats) const {
    glm::dvec3 l(0.0);
    if (nodes_.empty()) return l;
    uint64_t integrals = 0;
    const double min_solid = opt_.kappa * opt_.pixel_solid_angle;
    const double sigma_min = std::min(s.sigma_t.x, std::min(s.sigma_t.y, s.sigma_t.z));
    const double margin = log_margin(s.throughput);
    stats.nodes +=
        walk(s.o, s.d, float(std::min(s.length, 3e38)), [&](uint32_t id, const Node &n, float tn, float) {
            if (!accept(n, s.distance + double(tn), min_solid) && !attenuated(sigma_min, double(tn), margin))
                return true;
            l += gaussian_segment_radiance(gauss_[id], s);
            ++integrals;
            return false;
        });
    stats.integrals += integrals;
    return l;
}

uint64_t LodTree::add_pieces(const MediumSegment &ray, const std::vector<MediumPiece> &pieces,
                             glm::dvec3 &throughput, glm::dvec3 &out, EstimatorStats &stats) const {
    // Pieces after the throughput drops to 0 are not queried.
    thread_local std::vector<glm::dvec3> before;  // reused: no heap allocation per eye ray
    const size_t n = throughputs_before(pieces, throughput, before);
    if (n == 0 || nodes_.empty()) return n;
    // Criterion 3 per piece: the margin at its start and its least extinction.
    thread_local std::vector<double> margin, sigma_min;
    margin.resize(n);
    sigma_min.resize(n);
    for (size_t j = 0; j < n; ++j) {
        const glm::dvec3 &k = pieces[j].sigma_t;
        margin[j] = log_margin(max_channel(before[j]));
        sigma_min[j] = std::min(k.x, std::min(k.y, k.z));
    }
    const auto first_after = [&](double t) {  // the first piece ending after t
        return size_t(std::upper_bound(pieces.begin(), pieces.begin() + long(n), t,
                                       [](double v, const MediumPiece &p) { return v < p.t1; }) -
                      pieces.begin());
    };
    const double min_solid = opt_.kappa * opt_.pixel_solid_angle;
    stats.nodes +=
        walk(ray.o, ray.d, float(pieces[n - 1].t1), [&](uint32_t id, const Node &node, float tn, float tf) {
            const size_t j0 = first_after(double(tn));
            if (j0 == n) return false;  // past the last piece queried
            // Criterion 3 at the box entry: throughput there below tau_t.
            if (!accept(node, ray.distance + double(tn), min_solid) &&
                !attenuated(sigma_min[j0], double(tn) - pieces[j0].t0, margin[j0]))
                return true;
            // The pieces the box spans (with the slab test's tolerance), each a closed form; the
            // ray's quadratic is the Gaussian's once, moved to each piece's start (tc shifts).
            const PreparedGaussian &g = gauss_[id];
            const RayQuadratic q = ray_quadratic(g.rg, ray.o, ray.d);
            const glm::dvec3 fc = gaussian_phase(g, ray) * g.power;
            const double t_exit = double(tf) * (1 + 1e-6) + 1e-6;
            for (size_t j = j0; j < n && pieces[j].t0 <= t_exit; ++j) {
                const MediumPiece &p = pieces[j];
                RayQuadratic qj = q;
                qj.tc -= p.t0;
                out += before[j] * fc * segment_integral_rgb(g.rg, qj, p.sigma_t, 0.0, p.t1 - p.t0);
                ++stats.integrals;
            }
            return false;
        });
    return n;
}

}  // namespace vp
