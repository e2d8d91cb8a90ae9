// A static, balanced kd-tree over 3D points for k-nearest-neighbour queries: photon radii
// for the beam radiance estimate, surface photon lookups, and the near-neighbour candidates
// of the hierarchy builder. Each node owns a contiguous range of the permuted point order,
// so callers can hang their own per-node data (bounding boxes of photon spheres) on it.
#pragma once
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

namespace vp {

class PointKdTree {
public:
    struct Node {
        uint32_t begin = 0, end = 0;   // range in order()
        uint32_t left = 0, right = 0;  // child node indices; 0 for a leaf (the root is 0)
        float split = 0;
        uint8_t axis = 0;
        bool is_leaf() const { return left == 0; }
    };
    struct Neighbour {
        float dist2;
        uint32_t index;  // index into the points given to build()
        bool operator<(const Neighbour &o) const {
            return dist2 < o.dist2 || (dist2 == o.dist2 && index < o.index);
        }
    };

    struct Hit {
        // Left uninitialised: within() grows its output by whole leaves before it knows which
        // points are inside, and zeroing them first cost 6% of a surface-photon lookup.
        Hit() {}
        Hit(float d2, uint32_t i, uint32_t s) : dist2(d2), index(i), slot(s) {}
        float dist2;
        uint32_t index;  // into the points given to build()
        uint32_t slot;   // position in order(): callers keep per-point data in tree order
    };

    PointKdTree() = default;
    // Median split on the widest axis of each node's bounds; leaves hold <= leaf_size points.
    // The points are copied (in tree order) so queries touch contiguous memory.
    explicit PointKdTree(const std::vector<glm::vec3> &points, uint32_t leaf_size = 8);

    // The k nearest points to q with squared distance < max_dist2, sorted by (distance,
    // index) so ties resolve deterministically. `out` is reused between calls.
    void knn(const glm::vec3 &q, uint32_t k, std::vector<Neighbour> &out,
             float max_dist2 = std::numeric_limits<float>::infinity()) const;

    // Every point with squared distance < max_dist2, unordered. Returns false, with `out`
    // incomplete, as soon as more than `limit` points are found (a bounded search gives up
    // early when its radius guess was far too large). `out` is reused between calls.
    bool within(const glm::vec3 &q, float max_dist2, std::vector<Hit> &out,
                size_t limit = std::numeric_limits<size_t>::max()) const;

    size_t size() const { return order_.size(); }
    const std::vector<Node> &nodes() const { return nodes_; }
    // order()[i] is the original index of the i-th point in tree order.
    const std::vector<uint32_t> &order() const { return order_; }
    uint32_t depth() const { return depth_; }

private:
    uint32_t build(uint32_t begin, uint32_t end, uint32_t depth);
    std::vector<Node> nodes_;
    std::vector<uint32_t> order_;
    std::vector<glm::vec3> sorted_;
    uint32_t leaf_size_ = 8, depth_ = 0;
};

}  // namespace vp
