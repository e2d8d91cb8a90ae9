#include "cells.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vp {

void CellStats::add(const dvec3 &x, double w, const dvec3 &rgb) {
    double W1 = W + w;
    dvec3 d = x - m;
    if (W1 > 0) {
        m += d * (w / W1);
        M2 += Sym3::outer(d) * (W * w / W1);
    }
    W = W1;
    Q += w * w;
    ++n;
    phi += rgb;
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
        dvec3 d = a.m - b.m;
        r.m = (a.m * a.W + b.m * b.W) / r.W;
        r.M2 = a.M2 + b.M2 + Sym3::outer(d) * (a.W * b.W / r.W);
    }
    return r;
}

void CellStats::merge(const CellStats &o) { *this = merged(*this, o); }

CellStats direct_stats(const WeightedPoint *p, size_t n) {
    CellStats s;
    dvec3 sum(0.0);
    for (size_t i = 0; i < n; ++i) {
        double w = p[i].w;
        s.W += w;
        s.Q += w * w;
        sum += dvec3(p[i].pos) * w;
        s.phi += dvec3(p[i].phi);
    }
    s.n = n;
    if (s.W <= 0) return s;
    s.m = sum / s.W;
    for (size_t i = 0; i < n; ++i) s.M2 += Sym3::outer(dvec3(p[i].pos) - s.m) * double(p[i].w);
    return s;
}

namespace {
void bounds_of(const WeightedPoint *p, size_t n, glm::vec3 &lo, glm::vec3 &hi) {
    lo = glm::vec3(std::numeric_limits<float>::infinity());
    hi = -lo;
    for (size_t i = 0; i < n; ++i) {
        lo = glm::min(lo, p[i].pos);
        hi = glm::max(hi, p[i].pos);
    }
}
}  // namespace

void CellTree::build(std::vector<WeightedPoint> &&points, const CellTreeOptions &opt) {
    opt_ = opt;
    if (opt_.leaf_photons < 1) opt_.leaf_photons = 1;
    nodes_.clear();
    leaves_ = 0;
    max_depth_ = 0;
    auto end = std::remove_if(points.begin(), points.end(),
                              [](const WeightedPoint &p) { return !(p.w > 0); });
    points.erase(end, points.end());
    if (!points.empty()) {
        nodes_.reserve(4 * (points.size() / opt_.leaf_photons + 1));
        build_node(points.data(), points.size(), -1, 0);
    }
    nodes_.shrink_to_fit();
    std::vector<WeightedPoint>().swap(points);
}

int32_t CellTree::build_node(WeightedPoint *p, size_t n, int32_t parent, uint16_t depth) {
    int32_t self = int32_t(nodes_.size());
    nodes_.emplace_back();
    max_depth_ = std::max<uint32_t>(max_depth_, depth);
    {
        CellNode &c = nodes_.back();
        c.parent = parent;
        c.depth = depth;
        bounds_of(p, n, c.lo, c.hi);
    }
    glm::vec3 ext = nodes_[size_t(self)].hi - nodes_[size_t(self)].lo;
    int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
    size_t nl = 0;
    float split = 0;
    if (n > opt_.leaf_photons && ext[axis] > 0) {
        size_t mid = n / 2;
        std::nth_element(p, p + mid, p + n, [axis](const WeightedPoint &a, const WeightedPoint &b) {
            return a.pos[axis] < b.pos[axis];
        });
        split = p[mid].pos[axis];
        nl = size_t(std::partition(p, p + n, [&](const WeightedPoint &a) { return a.pos[axis] < split; }) - p);
        if (nl == 0) {  // the median is the minimum: put its ties on the left instead
            split = std::nextafter(split, std::numeric_limits<float>::infinity());
            nl = size_t(std::partition(p, p + n, [&](const WeightedPoint &a) { return a.pos[axis] < split; }) - p);
        }
    }
    if (nl == 0 || nl == n) {
        nodes_[size_t(self)].s = direct_stats(p, n);
        ++leaves_;
        return self;
    }
    build_node(p, nl, self, uint16_t(depth + 1));
    int32_t r = build_node(p + nl, n - nl, self, uint16_t(depth + 1));
    CellNode &c = nodes_[size_t(self)];
    c.right = r;
    c.axis = uint8_t(axis);
    c.split = split;
    c.s = CellStats::merged(nodes_[size_t(self + 1)].s, nodes_[size_t(r)].s);
    return self;
}

int32_t CellTree::leaf_of(const glm::vec3 &x) const {
    int32_t i = 0;
    while (!nodes_[size_t(i)].leaf()) {
        const CellNode &c = nodes_[size_t(i)];
        i = x[c.axis] < c.split ? i + 1 : c.right;
    }
    return i;
}

void CellTree::insert(const WeightedPoint *points, size_t n, bool refresh_now) {
    if (nodes_.empty()) return;
    for (size_t i = 0; i < n; ++i) {
        const WeightedPoint &p = points[i];
        if (!(p.w > 0)) continue;
        CellNode &leaf = nodes_[size_t(leaf_of(p.pos))];
        leaf.s.add(dvec3(p.pos), p.w, dvec3(p.phi));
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
}

}  // namespace vp
