// Volume estimators over Gaussians (docs/method.md §11.2, §11.3): brute force over a plain
// GMM, and hierarchical traversal of a GMM tree that stops at a node whose box the ray
// misses (the node is skipped), or that looks smaller than a pixel, or that lies behind
// strong attenuation (the node's own Gaussian replaces its subtree).
#pragma once
#include <algorithm>
#include <memory>
#include <vector>

#include "io/gmm_file.h"
#include "io/gmm_tree_file.h"
#include "tree/integrals.h"
#include "render/phase_lobe.h"
#include "render/volume_estimator.h"

namespace vp {

struct LodOptions {
    bool enabled = true;    // false: load_estimator renders the tree's leaves by brute force
    bool use_boxes = true;  // criterion 1
    // Criterion 2: node solid angle < kappa * pixel solid angle. Off by default: at one sample
    // a pixel a node a quarter pixel across still moves light between pixels where a caustic
    // is focused in the medium (the smoke's at 16M photons: relMSE 0.0055 with 0.25, 0.00065
    // without), and in the examples at 320 x 240 it saves no integral (docs/method.md §11.3).
    double kappa = 0;
    double tau_t = 0.02;           // criterion 3: throughput to the box entry < tau_t
    double pixel_solid_angle = 0;  // from the camera (0 disables criterion 2)
};

// Power-weighted Gaussian prepared for integration, with its lobe for anisotropic media.
struct PreparedGaussian {
    RayGaussian rg;
    glm::dvec3 power{0.0};
    PreparedHgLobe lobe, direct_lobe;
    double direct = 0;
};
// Throws Error naming the component if a covariance is not positive definite.
PreparedGaussian prepare_gaussian(const Gaussian &g, size_t index);

// f * c_s * I_s over a segment for one Gaussian. f is the isotropic 1/4pi when the medium is
// (s.g = 0), else the HG phase function averaged over the Gaussian's lobes toward the eye.
glm::dvec3 gaussian_segment_radiance(const PreparedGaussian &g, const MediumSegment &s);

class BruteForceGmm : public VolumeEstimator {
public:
    explicit BruteForceGmm(const std::vector<Gaussian> &components, std::string name = "gmm-brute-force");
    glm::dvec3 radiance(const MediumSegment &s, EstimatorStats &stats) const override;
    std::string name() const override { return name_; }

private:
    std::vector<PreparedGaussian> g_;
    std::string name_;
};

class LodTree : public VolumeEstimator {
public:
    LodTree(const GmmTree &tree, const LodOptions &opt);
    glm::dvec3 radiance(const MediumSegment &s, EstimatorStats &stats) const override;
    // A grid's run of pieces in one traversal: the cut is chosen once along the whole run (box
    // entry, distance and throughput there, as radiance() does for one segment), and each
    // accepted node is integrated over the pieces its box spans. Per piece, the default would
    // walk the tree's top again for every piece, a lattice cell or two long.
    uint64_t add_pieces(const MediumSegment &ray, const std::vector<MediumPiece> &pieces,
                        glm::dvec3 &throughput, glm::dvec3 &out, EstimatorStats &stats) const override;
    std::string name() const override { return "gmm-tree-lod"; }
    const LodOptions &options() const { return opt_; }

private:
    // What the traversal touches, kept compact for the cache; the Gaussians live apart. Nodes
    // are stored in the traversal's own order (depth first, left before right), so a node's
    // left child is the next node and a descent reads on along the array; 32 bytes each and
    // aligned, so that no node straddles two cache lines.
    struct alignas(32) Node {
        float lo[3], hi[3];        // conservative box
        float radius2 = 0;         // squared size of the node's detail, for the solid-angle test
        uint32_t right = kNoNode;  // kNoNode: a leaf; else the left child is this node + 1
        bool leaf() const { return right == kNoNode; }
    };
    static_assert(sizeof(Node) == 32, "a node is half a cache line");
    // The ray's entry tn (and exit tf) through node n's box, clipped to [0, end]; false when it
    // misses. Without boxes (use_boxes off) every node spans [0, end].
    bool box_span(const Node &n, const float o[3], const float inv[3], float end, float &tn, float &tf) const;
    bool accept(const Node &n, double distance, double min_solid) const;
    // Criterion 3 in log form, so that a node's test costs no exp: log(throughput / tau_t) at a
    // point (+inf without the criterion), and whether the throughput dt past that point, through
    // extinction at least sigma_min, has fallen below tau_t.
    double log_margin(double throughput) const;
    static bool attenuated(double sigma_min, double dt, double log_margin) {
        return sigma_min * std::max(0.0, dt) > log_margin;
    }
    // The traversal both queries share: from the root, in preorder, nodes whose box the ray
    // (origin, unit dir, far end at t = end) misses are skipped, and visit(id, node, tn, tf)
    // either uses the node (false) or asks for its children (true). Returns the nodes visited.
    template <class Visit>
    uint64_t walk(const glm::dvec3 &origin, const glm::dvec3 &dir, float end, Visit &&visit) const;
    std::vector<Node> nodes_;
    std::vector<PreparedGaussian> gauss_;
    size_t height_ = 0;  // nodes on the longest root-to-leaf path: bounds walk()'s stack
    LodOptions opt_;
};

}  // namespace vp
