// A bounding-volume hierarchy over axis-aligned boxes, for "which items' boxes overlap this
// box" queries: EM uses it over the influence boxes of the Gaussians to cull distant
// cell-Gaussian pairs (docs/method.md §6.2). Built by median splits of the box centres on the
// widest axis, so the build and every query are deterministic.
#pragma once
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace vp {

struct Box {
    glm::vec3 lo{0.f}, hi{0.f};
    bool overlaps(const Box &o) const {
        return lo.x <= o.hi.x && o.lo.x <= hi.x && lo.y <= o.hi.y && o.lo.y <= hi.y && lo.z <= o.hi.z &&
               o.lo.z <= hi.z;
    }
};

class BoxBvh {
public:
    // Items are the indices of `boxes`; an item whose box is empty (lo > hi) is left out.
    void build(const std::vector<Box> &boxes, uint32_t leaf_items = 4);
    bool empty() const { return nodes_.empty(); }
    size_t items() const { return items_.size(); }

    // Calls f(item) for every item whose box overlaps q.
    template <class F>
    void query(const Box &q, F &&f) const {
        if (nodes_.empty()) return;
        uint32_t stack[64];
        int top = 0;
        stack[top++] = 0;
        while (top > 0) {
            const Node &n = nodes_[stack[--top]];
            if (!n.box.overlaps(q)) continue;
            if (n.count > 0) {
                for (uint32_t i = n.first; i < n.first + n.count; ++i)
                    if (boxes_[i].overlaps(q)) f(items_[i]);
            } else {
                stack[top++] = n.first;                           // right child
                stack[top++] = uint32_t(&n - nodes_.data()) + 1;  // left child first
            }
        }
    }

private:
    struct Node {
        Box box;
        uint32_t first = 0;  // leaf: first item; inner: index of the right child
        uint32_t count = 0;  // leaf: item count; inner: 0 (left child follows the node)
    };
    uint32_t build_node(uint32_t begin, uint32_t end, std::vector<glm::vec3> &centres);
    std::vector<Node> nodes_;
    std::vector<uint32_t> items_;
    std::vector<Box> boxes_;  // item boxes, in items_ order
    uint32_t leaf_items_ = 4;
};

}  // namespace vp
