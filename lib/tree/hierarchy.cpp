#include "tree/hierarchy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include <tbb/parallel_for.h>

#include "util/error.h"
#include "tree/integrals.h"
#include "util/kdtree.h"
#include "scene/medium.h"
#include "util/progress.h"

namespace vp {

namespace {

double trace_product(const Sym3 &a, const Sym3 &b) {
    return a.xx * b.xx + a.yy * b.yy + a.zz * b.zz + 2 * (a.xy * b.xy + a.xz * b.xz + a.yz * b.yz);
}

double channel_mean(const glm::dvec3 &v) { return (v.x + v.y + v.z) / 3.0; }

Sym3 inverse_or_fail(const Sym3 &cov, const char *what, size_t index) {
    Cholesky c(cov);
    if (!c.ok) fail("%s %zu: covariance is not positive definite", what, index);
    return c.inverse();
}

// Symmetric KL from precomputed inverses.
double symmetric_kl(const Gaussian &g0, const Sym3 &p0, const Gaussian &g1, const Sym3 &p1) {
    glm::dvec3 d = g1.mean - g0.mean;
    return 0.5 * (trace_product(p1, g0.cov) + trace_product(p0, g1.cov) + (p0 + p1).quad(d)) - 3.0;
}

struct Edge {
    double cost;
    uint32_t a, b;  // positions in the current level, a < b
    bool operator<(const Edge &o) const {
        if (cost != o.cost) return cost < o.cost;
        return a != o.a ? a < o.a : b < o.b;
    }
};

float round_down(double v) {
    float f = float(v);
    return double(f) > v ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}
float round_up(double v) {
    float f = float(v);
    return double(f) < v ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}
}  // namespace

double kl_divergence(const Gaussian &g0, const Gaussian &g1) {
    Cholesky c0(g0.cov), c1(g1.cov);
    if (!c0.ok || !c1.ok) fail("KL divergence of a Gaussian whose covariance is not positive definite");
    Sym3 p1 = c1.inverse();
    glm::dvec3 d = g1.mean - g0.mean;
    return 0.5 * (trace_product(p1, g0.cov) + p1.quad(d) - 3.0 + c1.log_det() - c0.log_det());
}

double symmetric_kl(const Gaussian &g0, const Gaussian &g1) {
    return symmetric_kl(g0, inverse_or_fail(g0.cov, "component", 0), g1,
                        inverse_or_fail(g1.cov, "component", 1));
}

double merge_weight(const Gaussian &g) { return std::max(g.weight, 0.0); }

Gaussian merge_gaussians(const Gaussian &a, const Gaussian &b) {
    // EM weights (formats/gmm-tree.md); a fitted GMM has them proportional to the mean RGB
    // power. Zero weights on both sides fall back to the power, then to equal weights.
    double wa = merge_weight(a), wb = merge_weight(b);
    if (!(wa + wb > 0)) {
        wa = std::max(channel_mean(a.power), 0.0);
        wb = std::max(channel_mean(b.power), 0.0);
    }
    if (!(wa + wb > 0)) wa = wb = 1;
    double w = wa + wb, fa = wa / w, fb = wb / w;
    Gaussian m;
    m.power = a.power + b.power;
    m.weight = a.weight + b.weight;
    m.mean = fa * a.mean + fb * b.mean;
    glm::dvec3 d = a.mean - b.mean;
    m.cov = a.cov * fa + b.cov * fb + Sym3::outer(d) * (fa * fb);
    // Lobes merge by their first two moments too, the direct and the scattered photons' apart
    // (docs/method.md §2.4): the mean resultant shrinks where the mean directions disagree.
    const double da = fa * a.direct, db = fb * b.direct, sa = fa - da, sb = fb - db;
    m.direct = da + db;
    m.direct_lobe =
        lobe_from_sums(da + db, lobe_resultant(a.direct_lobe) * da + lobe_resultant(b.direct_lobe) * db,
                       lobe_second_moment(a.direct_lobe) * da + lobe_second_moment(b.direct_lobe) * db);
    m.lobe = lobe_from_sums(sa + sb, lobe_resultant(a.lobe) * sa + lobe_resultant(b.lobe) * sb,
                            lobe_second_moment(a.lobe) * sa + lobe_second_moment(b.lobe) * sb);
    return m;
}

double box_sigmas(const glm::dvec3 &power, const Sym3 &cov, double eps, double min_s, double max_s) {
    if (!(eps > 0)) return max_s;
    double peak = max_channel(power) * kIsotropicPhase * line_integral_peak_bound(cov);
    if (!(peak > eps)) return min_s;
    double s = std::sqrt(2 * std::log(peak / eps));
    return std::clamp(s, min_s, max_s);
}

double reference_radiance(const Gmm &gmm) {
    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
    double power = 0;
    for (const auto &g : gmm.components) {
        glm::dvec3 r = 2.0 * glm::sqrt(glm::dvec3(g.cov.xx, g.cov.yy, g.cov.zz));
        lo = glm::min(lo, g.mean - r);
        hi = glm::max(hi, g.mean + r);
        power += channel_mean(g.power);
    }
    glm::dvec3 e = hi - lo;
    double area = 2 * (e.x * e.y + e.y * e.z + e.z * e.x);
    if (!(area > 0) || !(power > 0)) return 0;
    // Cauchy: the mean chord of a convex body is 4V/S, so a uniform density P/V gives a
    // mean chord radiance of f P 4/S.
    return 4 * kIsotropicPhase * power / area;
}

void compute_boxes(GmmTree &tree, double eps, double min_s, double max_s) {
    for (size_t i = 0; i < tree.nodes.size(); ++i) {
        TreeNode &n = tree.nodes[i];
        double s = box_sigmas(n.g.power, n.g.cov, eps, min_s, max_s);
        glm::dvec3 r = s * glm::sqrt(glm::dvec3(n.g.cov.xx, n.g.cov.yy, n.g.cov.zz));
        for (int a = 0; a < 3; ++a) {
            n.box_min[a] = round_down(n.g.mean[a] - r[a]);
            n.box_max[a] = round_up(n.g.mean[a] + r[a]);
        }
        if (!n.is_leaf()) {  // children come first in node order
            for (uint32_t c : {n.left, n.right}) {
                n.box_min = glm::min(n.box_min, tree.nodes[c].box_min);
                n.box_max = glm::max(n.box_max, tree.nodes[c].box_max);
            }
        }
    }
}

namespace {

double pair_cost(const TreeNode &ni, const Sym3 &pi, const TreeNode &nj, const Sym3 &pj, PairCost cost) {
    double c = symmetric_kl(ni.g, pi, nj.g, pj);
    if (cost == PairCost::WeightedKl) {
        double wi = merge_weight(ni.g), wj = merge_weight(nj.g);
        c *= wi + wj > 0 ? wi * wj / (wi + wj) : 0.0;
    }
    return c;
}

std::vector<Edge> sorted_neighbour_edges(const GmmTree &tree, const std::vector<uint32_t> &level,
                                         const std::vector<Sym3> &precision, PairCost cost) {
    std::vector<uint32_t> order(level.size());
    for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
    auto key = [&](uint32_t i) {
        const glm::dvec3 &m = tree.nodes[level[i]].g.mean;
        return std::make_tuple(m.x, m.y, m.z, i);
    };
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key(a) < key(b); });
    std::vector<Edge> edges;
    for (size_t k = 1; k < order.size(); ++k) {
        uint32_t a = std::min(order[k - 1], order[k]), b = std::max(order[k - 1], order[k]);
        edges.push_back({pair_cost(tree.nodes[level[a]], precision[level[a]], tree.nodes[level[b]],
                                   precision[level[b]], cost),
                         a, b});
    }
    return edges;
}

}  // namespace

GmmTree build_hierarchy(const Gmm &gmm, const HierarchyOptions &opt, HierarchyStats *stats,
                        const std::function<void(uint64_t, uint64_t)> &progress) {
    double t_start = now_seconds();
    const size_t k = gmm.components.size();
    if (k > 0x7FFFFFFFu) fail("too many components for a tree (%zu)", k);
    GmmTree tree;
    tree.meta = gmm.meta;
    if (k == 0) {  // an empty model has an empty tree (formats/gmm-tree.md)
        if (stats) *stats = HierarchyStats();
        return tree;
    }
    tree.leaf_count = uint32_t(k);
    tree.nodes.reserve(2 * k - 1);
    std::vector<Sym3> precision;  // per node
    precision.reserve(2 * k - 1);
    for (size_t i = 0; i < k; ++i) {
        TreeNode n;
        n.g = gmm.components[i];
        precision.push_back(inverse_or_fail(n.g.cov, "component", i));
        tree.nodes.push_back(n);
    }
    std::vector<uint32_t> level(k);
    for (size_t i = 0; i < k; ++i) level[i] = uint32_t(i);
    uint32_t rounds = 0;
    const uint32_t K = std::max<uint32_t>(1, opt.neighbours);
    while (level.size() > 1) {
        ++rounds;
        const size_t n = level.size();
        std::vector<glm::vec3> means(n);
        for (size_t i = 0; i < n; ++i) means[i] = glm::vec3(tree.nodes[level[i]].g.mean);
        PointKdTree kd(means, 8);
        const uint32_t want = uint32_t(std::min<size_t>(K + 1, n));
        std::vector<std::vector<Edge>> per(n);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 256), [&](const tbb::blocked_range<size_t> &r) {
            std::vector<PointKdTree::Neighbour> nb;
            for (size_t i = r.begin(); i != r.end(); ++i) {
                kd.knn(means[i], want, nb);
                const TreeNode &ni = tree.nodes[level[i]];
                for (const auto &x : nb) {
                    if (x.index == i) continue;
                    const TreeNode &nj = tree.nodes[level[x.index]];
                    double c = pair_cost(ni, precision[level[i]], nj, precision[level[x.index]], opt.cost);
                    uint32_t a = uint32_t(std::min<size_t>(i, x.index)),
                             b = uint32_t(std::max<size_t>(i, x.index));
                    per[i].push_back({c, a, b});
                }
            }
        });
        std::vector<Edge> edges;
        for (auto &v : per) edges.insert(edges.end(), v.begin(), v.end());
        per.clear();
        // The kd-tree's float distances overflow for means beyond ~1e19 and find no pair at
        // all; neighbours in the order of the means (x, then y, z) in double always give one.
        if (edges.empty()) edges = sorted_neighbour_edges(tree, level, precision, opt.cost);
        for (Edge &e : edges)
            if (std::isnan(e.cost)) e.cost = std::numeric_limits<double>::infinity();
        std::sort(edges.begin(), edges.end());
        std::vector<char> matched(n, 0);
        std::vector<uint32_t> next;
        next.reserve(n / 2 + 1);
        for (const Edge &e : edges) {
            if (matched[e.a] || matched[e.b]) continue;
            matched[e.a] = matched[e.b] = 1;
            TreeNode m;
            uint32_t ia = level[e.a], ib = level[e.b];
            m.g = merge_gaussians(tree.nodes[ia].g, tree.nodes[ib].g);
            m.left = ia;
            m.right = ib;
            uint32_t id = uint32_t(tree.nodes.size());
            tree.nodes[ia].parent = tree.nodes[ib].parent = id;
            Cholesky c(m.g.cov);
            if (!c.ok)
                fail("merging nodes %u and %u gave a covariance that is not positive definite", ia, ib);
            precision.push_back(c.inverse());
            tree.nodes.push_back(m);
            next.push_back(id);
        }
        for (size_t i = 0; i < n; ++i)
            if (!matched[i]) next.push_back(level[i]);
        level.swap(next);
        if (progress) progress(tree.nodes.size() - k, k - 1);
    }
    double eps = opt.eps_radiance > 0 ? opt.eps_radiance : opt.eps_relative * reference_radiance(gmm);
    compute_boxes(tree, eps, opt.min_sigmas, opt.max_sigmas);
    if (stats) {
        stats->rounds = rounds;
        stats->eps_radiance = eps;
        std::vector<uint32_t> depth(tree.nodes.size(), 1);
        uint32_t dmax = 1;
        for (size_t i = tree.nodes.size(); i-- > 0;) {
            const TreeNode &nd = tree.nodes[i];
            if (nd.parent != kNoNode) depth[i] = depth[nd.parent] + 1;
            dmax = std::max(dmax, depth[i]);
        }
        stats->depth = dmax;
        stats->build_seconds = now_seconds() - t_start;
    }
    return tree;
}

}  // namespace vp
