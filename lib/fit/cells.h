// Cells for accelerated EM (docs/method.md §4): a kd-tree over the photons whose every node holds
// the weighted sufficient statistics of the photons inside it, in double precision and centred
// (mean plus scatter about the mean, never raw second moments). The photons are not kept: once
// binned they are dropped, and later photons only update the statistics of the fixed tree.
#pragma once
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "util/linalg.h"
#include "io/photon_file.h"

namespace vp {

// A photon reduced to what the fit needs. w is the scalar EM weight: the mean of the three RGB
// power channels (so grey photons of equal power all weigh the same and the RGB sums in `phi`
// carry the colour).
struct WeightedPoint {
    glm::vec3 pos{0.f};
    float w = 0.f;
    glm::vec3 phi{0.f};
    glm::vec3 dir{0.f};   // unit direction of travel on arrival (0: unknown)
    bool direct = false;  // arrived straight from a light (depth 0)
};

inline float photon_weight(const Photon &p) { return (p.power.x + p.power.y + p.power.z) / 3.f; }
inline WeightedPoint weighted_point(const Photon &p) {
    return {p.pos, photon_weight(p), p.power, p.dir, p.depth == 0};
}

// Weighted statistics of a set of points.
struct CellStats {
    double W = 0;         // Σ w
    double Q = 0;         // Σ w², for the effective sample count W²/Q
    uint64_t n = 0;       // raw count
    glm::dvec3 m{0.0};    // weighted mean
    Sym3 M2;              // Σ w (x − m)(x − m)ᵀ
    glm::dvec3 phi{0.0};  // Σ RGB power

    double n_eff() const { return Q > 0 ? W * W / Q : 0.0; }
    Sym3 cov() const { return W > 0 ? M2 * (1.0 / W) : Sym3(); }  // V = M2 / W
    // Weighted Welford step (docs/method.md §4.2).
    void add(const glm::dvec3 &x, double w, const glm::dvec3 &rgb);
    // Chan's parallel merge (docs/method.md §4.2): a ∪ b.
    static CellStats merged(const CellStats &a, const CellStats &b);
};

// The direction statistics of a set of points, for the lobes (docs/method.md §2.4): plain sums,
// so they merge by adding. Kept beside the tree's nodes, and only where lobes are fitted: they
// are more than half of a node.
struct DirectionSums {
    glm::dvec3 D{0.0};  // Σ w d over the unit incident directions
    Sym3 DD;            // Σ w d dᵀ
    double W0 = 0;      // the same three sums over the direct photons (depth 0) alone
    glm::dvec3 D0{0.0};
    Sym3 DD0;

    void add(const glm::dvec3 &dir, double w, bool direct);
    DirectionSums &operator+=(const DirectionSums &o);
    // += o · q (the E-step's responsibility-weighted sums of a component; inline, as it runs
    // once a kept pair).
    void add_scaled(const DirectionSums &o, double q) {
        D += o.D * q;
        DD += o.DD * q;
        if (o.W0 > 0) {
            W0 += o.W0 * q;
            D0 += o.D0 * q;
            DD0 += o.DD0 * q;
        }
    }
};

struct CellNode {
    CellStats s;
    glm::vec3 lo{0.f}, hi{0.f};  // bounds of the photons binned here so far (empty: lo > hi)
    int32_t right = -1;          // inner nodes: the left child is the next node (preorder)
    int32_t parent = -1;
    uint8_t axis = 0;  // 0-2: position x, y, z; 3-5: direction of travel x, y, z
    float split = 0;   // the point's coordinate on that axis < split goes left
    uint16_t depth = 0;
    bool leaf() const { return right < 0; }
    int32_t left(int32_t self) const { return self + 1; }
};

// gmm-fit's and gmm-init's --direction-split-photons: the broad optimum of docs/method.md §2.4.
constexpr uint32_t kDefaultDirectionSplitPhotons = 512;

struct CellTreeOptions {
    uint32_t leaf_photons = 8;  // a node with at most this many photons is a leaf
    bool directions = true;     // keep each node's DirectionSums (false: no lobes to fit)
    // With directions: nodes of at most this many photons whose directions spread split on a
    // direction axis (CellNode::axis 3-5; cells.cpp direction_axis). 0: position only.
    uint32_t direction_split_photons = 0;
};

class CellTree {
public:
    CellTree() = default;
    // Builds over `points` (points with w <= 0 are skipped) by median splits on the widest
    // axis of the photon bounds; consumes and frees the array.
    void build(std::vector<WeightedPoint> &&points, const CellTreeOptions &opt = {});
    // Bins more photons into the fixed tree: each descends by the split planes to a leaf,
    // whose statistics it joins; every inner node is then recomputed from its children.
    // With refresh false the inner nodes are stale until refresh() is called (to bin many
    // batches at the cost of one sweep).
    void insert(const WeightedPoint *points, size_t n, bool refresh = true);
    void insert(const std::vector<WeightedPoint> &p, bool refresh = true) {
        insert(p.data(), p.size(), refresh);
    }
    void refresh();

    const std::vector<CellNode> &nodes() const { return nodes_; }
    const CellNode &node(int32_t i) const { return nodes_[size_t(i)]; }
    const CellNode &root() const { return nodes_.front(); }
    bool has_directions() const { return opt_.directions; }
    const DirectionSums &directions(int32_t i) const { return dirs_[size_t(i)]; }
    bool empty() const { return nodes_.empty() || nodes_.front().s.W <= 0; }
    int32_t leaf_of(const WeightedPoint &p) const;
    size_t leaves() const { return leaves_; }
    std::vector<int32_t> leaf_ids() const;  // every leaf, in node order (the finest cut)
    uint32_t max_depth() const { return max_depth_; }
    // Memory held by the tree (bytes).
    size_t bytes() const { return nodes_.size() * sizeof(CellNode) + dirs_.size() * sizeof(DirectionSums); }

private:
    // The direction sums of nodes that are leaves, from the points in leaf order; then their
    // parents'.
    void build_directions(const std::vector<WeightedPoint> &points);
    void refresh_directions();
    std::vector<CellNode> nodes_;
    std::vector<DirectionSums> dirs_;  // beside nodes_, when opt_.directions
    CellTreeOptions opt_;
    size_t leaves_ = 0;
    uint32_t max_depth_ = 0;
};

// The statistics of a range of points computed directly, two-pass (for leaves and tests).
CellStats direct_stats(const WeightedPoint *p, size_t n);
DirectionSums direction_sums(const WeightedPoint *p, size_t n);

}  // namespace vp
