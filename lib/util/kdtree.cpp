#include "util/kdtree.h"

#include <algorithm>
#include <numeric>

#include <tbb/task_group.h>

#include "util/huge_pages.h"

namespace vp {

namespace {
// Nodes of the subtree over n points: fixed by n alone (the split is at n/2), which lets
// both halves be built in parallel into preassigned slots.
uint32_t subtree_nodes(uint32_t n, uint32_t leaf) {
    if (n <= leaf) return 1;
    return 1 + subtree_nodes(n / 2, leaf) + subtree_nodes(n - n / 2, leaf);
}
}  // namespace

PointKdTree::PointKdTree(const std::vector<glm::vec3> &points, uint32_t leaf_size)
    : leaf_size_(std::max<uint32_t>(1, leaf_size)) {
    const uint32_t n = uint32_t(points.size());
    if (n == 0) return;
    // Points travel with their indices so the partitioning reads contiguous memory.
    struct Item {
        glm::vec3 p;
        uint32_t i;
    };
    std::vector<Item> items;
    assign_huge(items, n);
    for (uint32_t i = 0; i < n; ++i) items[i] = {points[i], i};
    assign_huge(nodes_, subtree_nodes(n, leaf_size_));
    struct Builder {
        PointKdTree &t;
        std::vector<Item> &items;
        void run(uint32_t slot, uint32_t begin, uint32_t end) {
            Node &nd = t.nodes_[slot];
            nd.begin = begin;
            nd.end = end;
            const uint32_t n = end - begin;
            if (n <= t.leaf_size_) return;
            glm::vec3 lo(std::numeric_limits<float>::infinity()), hi(-lo);
            for (uint32_t i = begin; i < end; ++i) {
                lo = glm::min(lo, items[i].p);
                hi = glm::max(hi, items[i].p);
            }
            glm::vec3 ext = hi - lo;
            const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
            const uint32_t mid = begin + n / 2;
            // Ties broken by index: the tree does not depend on the nth_element internals.
            std::nth_element(items.begin() + begin, items.begin() + mid, items.begin() + end,
                             [axis](const Item &a, const Item &b) {
                                 return a.p[axis] < b.p[axis] || (a.p[axis] == b.p[axis] && a.i < b.i);
                             });
            nd.axis = uint8_t(axis);
            nd.split = items[mid].p[axis];
            const uint32_t left = slot + 1, right = left + subtree_nodes(n / 2, t.leaf_size_);
            nd.left = left;
            nd.right = right;
            if (n > 50000) {
                tbb::task_group g;
                g.run([&] { run(left, begin, mid); });
                run(right, mid, end);
                g.wait();
            } else {
                run(left, begin, mid);
                run(right, mid, end);
            }
        }
    };
    Builder{*this, items}.run(0, 0, n);
    assign_huge(order_, n);
    assign_huge(sorted_, n);
    for (uint32_t i = 0; i < n; ++i) {
        order_[i] = items[i].i;
        sorted_[i] = items[i].p;
    }
    // Depth bounds the traversal stacks of callers.
    struct D {
        const std::vector<Node> &nodes;
        uint32_t go(uint32_t i) const {
            return nodes[i].is_leaf() ? 1 : 1 + std::max(go(nodes[i].left), go(nodes[i].right));
        }
    };
    depth_ = D{nodes_}.go(0);
}

void PointKdTree::knn(const glm::vec3 &q, uint32_t k, std::vector<Neighbour> &out, float max_dist2) const {
    out.clear();
    if (k == 0 || nodes_.empty()) return;
    // The best k so far: a max-heap on (dist2, index), sorted at the end.
    float worst = max_dist2;
    struct Item {
        uint32_t node;
        float d2;  // lower bound on the distance to anything in the node
    };
    Item stack[128];
    int sp = 0;
    stack[sp++] = {0, 0.f};
    while (sp > 0) {
        Item it = stack[--sp];
        if (it.d2 > worst) continue;  // ties may still win on index
        const Node *nd = &nodes_[it.node];
        while (!nd->is_leaf()) {
            float diff = q[nd->axis] - nd->split;
            uint32_t near = diff < 0 ? nd->left : nd->right;
            uint32_t far = diff < 0 ? nd->right : nd->left;
            float fd2 = std::max(it.d2, diff * diff);
            if (fd2 <= worst) stack[sp++] = {far, fd2};
            nd = &nodes_[near];
        }
        for (uint32_t i = nd->begin; i < nd->end; ++i) {
            glm::vec3 d = sorted_[i] - q;
            Neighbour nb{glm::dot(d, d), order_[i]};
            if (out.size() == k) {
                if (!(nb < out.front())) continue;
                std::pop_heap(out.begin(), out.end());
                out.back() = nb;
            } else if (!(nb.dist2 < max_dist2)) {
                continue;
            } else {
                out.push_back(nb);
            }
            std::push_heap(out.begin(), out.end());
            if (out.size() == k) worst = out.front().dist2;
        }
    }
    std::sort_heap(out.begin(), out.end());
}

bool PointKdTree::within(const glm::vec3 &q, float max_dist2, std::vector<Hit> &out, size_t limit) const {
    out.clear();
    if (nodes_.empty()) return true;
    struct Item {
        uint32_t node;
        float d2;  // lower bound on the distance to anything in the node
    };
    Item stack[128];
    int sp = 0;
    stack[sp++] = {0, 0.f};
    while (sp > 0) {
        const Item it = stack[--sp];
        const Node *nd = &nodes_[it.node];
        while (!nd->is_leaf()) {
            const float diff = q[nd->axis] - nd->split;
            const float fd2 = std::max(it.d2, diff * diff);
            if (fd2 < max_dist2) stack[sp++] = {diff < 0 ? nd->right : nd->left, fd2};
            nd = &nodes_[diff < 0 ? nd->left : nd->right];
        }
        // Written unconditionally and kept by the test's outcome: whether a point is inside
        // is a coin toss near the rim, and a branch on it mispredicts.
        size_t n = out.size();
        out.resize(n + (nd->end - nd->begin));
        for (uint32_t i = nd->begin; i < nd->end; ++i) {
            const glm::vec3 d = sorted_[i] - q;
            const float d2 = glm::dot(d, d);
            out[n] = {d2, order_[i], i};
            n += d2 < max_dist2;
        }
        out.resize(n);
        if (n > limit) return false;
    }
    return true;
}

}  // namespace vp
