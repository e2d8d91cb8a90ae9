// The level-of-detail hierarchy over a fitted GMM (docs/method.md §9, §9.4): rounds of
// pairing Gaussians of small symmetric KL divergence among near neighbours, each pair
// replaced by its moment-matched merge, until one root remains; then conservative
// per-node boxes from a radiance threshold.
#pragma once
#include <functional>
#include <string>

#include "io/gmm_file.h"
#include "io/gmm_tree_file.h"

namespace vp {

// KL(N0 || N1) and the symmetric KL(N0||N1) + KL(N1||N0) between single Gaussians.
double kl_divergence(const Gaussian &g0, const Gaussian &g1);
double symmetric_kl(const Gaussian &g0, const Gaussian &g1);

// The scalar weight a merge matches moments with: the EM weight (formats/gmm-tree.md).
double merge_weight(const Gaussian &g);

// Moment-matched merge (Goldberger-Roweis refit of two components): the result has the
// summed power and EM weight and the mean and covariance of the two-component mixture
// weighted by the EM weights (by the mean RGB power if both weights are zero), and the lobe
// of the same weights' first two direction moments.
Gaussian merge_gaussians(const Gaussian &a, const Gaussian &b);

enum class PairCost { SymmetricKl, WeightedKl };  // weighted: times w1 w2 / (w1 + w2), EM weights

struct HierarchyOptions {
    uint32_t neighbours = 12;  // Euclidean near-neighbour candidates per node and round
    PairCost cost = PairCost::SymmetricKl;
    // Radiance threshold for the boxes: eps_radiance if > 0, else eps_relative times the
    // mean chord radiance 4 f P / S of the total power P spread over the box of the
    // components' 2-sigma extents (surface S).
    double eps_radiance = 0;
    double eps_relative = 1e-3;
    double min_sigmas = 2;  // box half-extent at least this many standard deviations
    double max_sigmas = 8;  // and at most this many (exp(-32) of the peak: no visible loss)
};

struct HierarchyStats {
    uint32_t rounds = 0;
    uint32_t depth = 0;
    double eps_radiance = 0;  // the threshold actually used
    double build_seconds = 0;
};

// Builds the tree. Leaves keep the input order (node i = component i); no components give
// an empty tree. A component whose covariance is not positive definite is an error. progress(done, total) reports merges.
GmmTree build_hierarchy(const Gmm &gmm, const HierarchyOptions &opt, HierarchyStats *stats = nullptr,
                        const std::function<void(uint64_t, uint64_t)> &progress = {});

// The box radius, in standard deviations, that bounds what a Gaussian of RGB power `power`
// and covariance `cov` gives any ray missing its box by eps_radiance (docs/method.md §9.4).
double box_sigmas(const glm::dvec3 &power, const Sym3 &cov, double eps_radiance, double min_sigmas,
                  double max_sigmas);

// Recomputes every node's box for a radiance threshold (leaves from their ellipsoids, inner
// nodes as the union of their children's and their own representative's box), rounded
// outward to float so the stored box stays conservative.
void compute_boxes(GmmTree &tree, double eps_radiance, double min_sigmas, double max_sigmas);

// The default radiance threshold of a mixture (see HierarchyOptions::eps_relative).
double reference_radiance(const Gmm &gmm);

}  // namespace vp
