#include "fit/cells.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_invoke.h>

#include "util/huge_pages.h"

namespace vp {

void CellStats::add(const glm::dvec3 &x, double w, const glm::dvec3 &rgb) {
    double W1 = W + w;
    glm::dvec3 d = x - m;
    if (W1 > 0) {
        m += d * (w / W1);
        M2 += Sym3::outer(d) * (W * w / W1);
    }
    W = W1;
    Q += w * w;
    ++n;
    phi += rgb;
}

void DirectionSums::add(const glm::dvec3 &dir, double w, bool direct) {
    D += dir * w;
    DD += Sym3::outer(dir) * w;
    if (direct) {
        W0 += w;
        D0 += dir * w;
        DD0 += Sym3::outer(dir) * w;
    }
}

DirectionSums &DirectionSums::operator+=(const DirectionSums &o) {
    D += o.D;
    DD += o.DD;
    W0 += o.W0;
    D0 += o.D0;
    DD0 += o.DD0;
    return *this;
}

CellStats CellStats::merged(const CellStats &a, const CellStats &b) {
    if (a.W <= 0 && a.n == 0) return b;
    if (b.W <= 0 && b.n == 0) return a;
    CellStats r;
    r.W = a.W + b.W;
    r.Q = a.Q + b.Q;
    r.n = a.n + b.n;
    r.phi = a.phi + b.phi;
    if (r.W > 0) {
        glm::dvec3 d = a.m - b.m;
        r.m = (a.m * a.W + b.m * b.W) / r.W;
        r.M2 = a.M2 + b.M2 + Sym3::outer(d) * (a.W * b.W / r.W);
    }
    return r;
}

CellStats direct_stats(const WeightedPoint *p, size_t n) {
    CellStats s;
    glm::dvec3 sum(0.0);
    for (size_t i = 0; i < n; ++i) {
        double w = p[i].w;
        s.W += w;
        s.Q += w * w;
        sum += glm::dvec3(p[i].pos) * w;
        s.phi += glm::dvec3(p[i].phi);
    }
    s.n = n;
    if (s.W <= 0) return s;
    s.m = sum / s.W;
    for (size_t i = 0; i < n; ++i) s.M2 += Sym3::outer(glm::dvec3(p[i].pos) - s.m) * double(p[i].w);
    return s;
}

DirectionSums direction_sums(const WeightedPoint *p, size_t n) {
    DirectionSums d;
    for (size_t i = 0; i < n; ++i) d.add(glm::dvec3(p[i].dir), p[i].w, p[i].direct);
    return d;
}

namespace {
// Axes 0-2 split on the position, 3-5 on the direction of travel.
inline int widest_axis(const glm::vec3 &e) { return e.x >= e.y && e.x >= e.z ? 0 : (e.y >= e.z ? 1 : 2); }
inline float coord(const WeightedPoint &a, int ax) { return ax < 3 ? a.pos[ax] : a.dir[ax - 3]; }

// A node's photons in one pass: their position bounds and, where the node may split on
// direction (`dirs`), their weighted direction sum and direction bounds.
struct NodeScan {
    glm::vec3 lo{std::numeric_limits<float>::infinity()}, hi{-std::numeric_limits<float>::infinity()};
    bool dirs = false;
    glm::dvec3 D{0.0};
    double W = 0;
    glm::vec3 dlo{2.f}, dhi{-2.f};
};
NodeScan scan_node(const WeightedPoint *p, size_t n, bool dirs) {
    NodeScan s;
    s.dirs = dirs;
    if (!dirs) {
        for (size_t i = 0; i < n; ++i) {
            s.lo = glm::min(s.lo, p[i].pos);
            s.hi = glm::max(s.hi, p[i].pos);
        }
        return s;
    }
    for (size_t i = 0; i < n; ++i) {
        s.lo = glm::min(s.lo, p[i].pos);
        s.hi = glm::max(s.hi, p[i].pos);
        s.D += glm::dvec3(p[i].dir) * double(p[i].w);
        s.W += p[i].w;
        s.dlo = glm::min(s.dlo, p[i].dir);
        s.dhi = glm::max(s.dhi, p[i].dir);
    }
    return s;
}

// A node of at most opt.direction_split_photons photons whose directions spread more than
// kDirectionSpread (1 − their mean resultant length) splits on the widest direction axis
// instead: below that size cells separate directions, which the joint E-step can then give
// to different Gaussians at one place (docs/method.md §2.4).
constexpr double kDirectionSpread = 0.02;
bool may_split_on_direction(const CellTreeOptions &opt, size_t n) {
    return opt.directions && n <= opt.direction_split_photons && n > opt.leaf_photons;
}
int direction_axis(const NodeScan &s) {
    if (!s.dirs || !(s.W > 0) || !(1 - glm::length(s.D) / s.W > kDirectionSpread)) return -1;
    const glm::vec3 e = s.dhi - s.dlo;
    const int a = widest_axis(e);
    return e[a] > 0 ? 3 + a : -1;  // unknown directions (0) spread fully but cannot be split
}

// Splits p[0, n) at the median of axis Ax: the size of the left part (coordinate < split).
// The axis is a template argument so that the comparisons of nth_element and partition read
// one float each: with it at run time, each read was a branch on the axis (the build was a
// fifth of gmm-fit's samples on examples/smoke), and the points end in the same order.
template <int Ax>
inline float coord_on(const WeightedPoint &a) {
    if constexpr (Ax < 3)
        return a.pos[Ax];
    else
        return a.dir[Ax - 3];
}
template <int Ax>
size_t split_at_median(WeightedPoint *p, size_t n, float &split) {
    const auto less = [](const WeightedPoint &a, const WeightedPoint &b) {
        return coord_on<Ax>(a) < coord_on<Ax>(b);
    };
    size_t mid = n / 2;
    std::nth_element(p, p + mid, p + n, less);
    split = coord_on<Ax>(p[mid]);
    float s = split;
    const auto below = [&s](const WeightedPoint &a) { return coord_on<Ax>(a) < s; };
    // nth_element left [mid, n) at or above the split: std::partition over [0, mid) alone makes
    // the very swaps it makes over [0, n) (its scan from the right passes that part without
    // one), so the points end in the same order at half the reads.
    size_t nl = size_t(std::partition(p, p + mid, below) - p);
    if (nl == 0) {  // the median is the minimum: put its ties on the left instead
        split = s = std::nextafter(split, std::numeric_limits<float>::infinity());
        nl = size_t(std::partition(p, p + n, below) - p);
    }
    return nl == n ? 0 : nl;
}
using SplitAtMedian = size_t (*)(WeightedPoint *, size_t, float &);
constexpr SplitAtMedian kSplitAtMedian[6] = {split_at_median<0>, split_at_median<1>, split_at_median<2>,
                                             split_at_median<3>, split_at_median<4>, split_at_median<5>};

// Splits p[0, n) at the median of the widest axis of its bounds (or of its directions, above):
// returns the size of the left part (coordinate < split), or 0 if the node must be a leaf.
size_t split_points(WeightedPoint *p, size_t n, const NodeScan &scan, const CellTreeOptions &opt, int &axis,
                    float &split) {
    glm::vec3 ext = scan.hi - scan.lo;
    axis = widest_axis(ext);
    if (n <= opt.leaf_photons || !(ext[axis] > 0)) return 0;
    const int d = direction_axis(scan);
    if (d >= 0) axis = d;
    return kSplitAtMedian[axis](p, n, split);
}

// Appends the subtree over p[0, n) to `out` in preorder (indices local to `out`).
// The two subtrees of the top kParallelDepth levels (if large) are built on two tasks and
// spliced, which gives the same nodes in the same order as the serial build; deeper levels
// are serial, as splicing copies the nodes of the right subtree.
constexpr size_t kParallelPhotons = size_t(1) << 16;
constexpr uint16_t kParallelDepth = 2;

int32_t build_subtree(WeightedPoint *p, size_t n, int32_t parent, uint16_t depth, const CellTreeOptions &opt,
                      std::vector<CellNode> &out) {
    int32_t self = int32_t(out.size());
    out.emplace_back();
    CellNode c;
    c.parent = parent;
    c.depth = depth;
    const NodeScan scan = scan_node(p, n, may_split_on_direction(opt, n));
    c.lo = scan.lo;
    c.hi = scan.hi;
    int axis;
    float split = 0;
    size_t nl = split_points(p, n, scan, opt, axis, split);
    if (nl == 0) {
        c.s = direct_stats(p, n);
        out[size_t(self)] = c;
        return self;
    }
    c.axis = uint8_t(axis);
    c.split = split;
    int32_t r;
    if (n > kParallelPhotons && depth < kParallelDepth) {
        // The left subtree goes straight after this node; the right one is built beside it
        // and appended, so only half the nodes are copied.
        std::vector<CellNode> R;
        tbb::parallel_invoke([&] { build_subtree(p, nl, self, uint16_t(depth + 1), opt, out); },
                             [&] {
                                 reserve_huge(R, 4 * (n - nl) / opt.leaf_photons + 1);
                                 build_subtree(p + nl, n - nl, -1, uint16_t(depth + 1), opt, R);
                             });
        int32_t base = int32_t(out.size());
        out.reserve(out.size() + R.size());
        for (CellNode &x : R) {
            x.parent = x.parent < 0 ? self : x.parent + base;
            if (x.right >= 0) x.right += base;
            out.push_back(x);
        }
        r = base;
    } else {
        build_subtree(p, nl, self, uint16_t(depth + 1), opt, out);
        r = build_subtree(p + nl, n - nl, self, uint16_t(depth + 1), opt, out);
    }
    c.right = r;
    c.s = CellStats::merged(out[size_t(self + 1)].s, out[size_t(r)].s);
    out[size_t(self)] = c;
    return self;
}
}  // namespace

void CellTree::build(std::vector<WeightedPoint> &&points, const CellTreeOptions &opt) {
    opt_ = opt;
    if (opt_.leaf_photons < 1) opt_.leaf_photons = 1;
    nodes_.clear();
    leaves_ = 0;
    max_depth_ = 0;
    auto end =
        std::remove_if(points.begin(), points.end(), [](const WeightedPoint &p) { return !(p.w > 0); });
    points.erase(end, points.end());
    if (!points.empty()) {
        reserve_huge(nodes_, 4 * (points.size() / opt_.leaf_photons + 1));
        build_subtree(points.data(), points.size(), -1, 0, opt_, nodes_);
    }
    for (const CellNode &c : nodes_) {
        leaves_ += c.leaf();
        max_depth_ = std::max<uint32_t>(max_depth_, c.depth);
    }
    dirs_.clear();
    if (opt_.directions) build_directions(points);
    std::vector<WeightedPoint>().swap(points);
}

void CellTree::build_directions(const std::vector<WeightedPoint> &points) {
    // The build partitions the points in place, so in preorder each leaf's points follow the
    // previous leaf's.
    assign_huge(dirs_, nodes_.size());
    size_t at = 0;
    for (size_t k = 0; k < nodes_.size(); ++k) {
        if (!nodes_[k].leaf()) continue;
        dirs_[k] = direction_sums(points.data() + at, nodes_[k].s.n);
        at += nodes_[k].s.n;
    }
    refresh_directions();
}

void CellTree::refresh_directions() {
    for (size_t k = dirs_.size(); k-- > 0;) {
        const CellNode &c = nodes_[k];
        if (c.leaf()) continue;
        dirs_[k] = dirs_[k + 1];
        dirs_[k] += dirs_[size_t(c.right)];
    }
}

int32_t CellTree::leaf_of(const WeightedPoint &p) const {
    int32_t i = 0;
    while (!nodes_[size_t(i)].leaf()) {
        const CellNode &c = nodes_[size_t(i)];
        i = coord(p, c.axis) < c.split ? i + 1 : c.right;
    }
    return i;
}

std::vector<int32_t> CellTree::leaf_ids() const {
    std::vector<int32_t> ids;
    ids.reserve(leaves_);
    for (size_t i = 0; i < nodes_.size(); ++i)
        if (nodes_[i].leaf()) ids.push_back(int32_t(i));
    return ids;
}

void CellTree::insert(const WeightedPoint *points, size_t n, bool refresh_now) {
    if (nodes_.empty()) return;
    for (size_t i = 0; i < n; ++i) {
        const WeightedPoint &p = points[i];
        if (!(p.w > 0)) continue;
        const int32_t at = leaf_of(p);
        CellNode &leaf = nodes_[size_t(at)];
        leaf.s.add(glm::dvec3(p.pos), p.w, glm::dvec3(p.phi));
        if (opt_.directions) dirs_[size_t(at)].add(glm::dvec3(p.dir), p.w, p.direct);
        leaf.lo = glm::min(leaf.lo, p.pos);
        leaf.hi = glm::max(leaf.hi, p.pos);
    }
    if (refresh_now) refresh();
}

void CellTree::refresh() {
    // Preorder: children come after their parent, so a reverse sweep sees them first.
    for (size_t k = nodes_.size(); k-- > 0;) {
        CellNode &c = nodes_[k];
        if (c.leaf()) continue;
        const CellNode &l = nodes_[k + 1], &r = nodes_[size_t(c.right)];
        c.s = CellStats::merged(l.s, r.s);
        c.lo = glm::min(l.lo, r.lo);
        c.hi = glm::max(l.hi, r.hi);
    }
    refresh_directions();
}

}  // namespace vp
