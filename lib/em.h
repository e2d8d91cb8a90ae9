// Accelerated EM on a cut of cells (Verbeek, Nunnink & Vlassis 2006; algorithm.md §4, §7, §8,
// §11): all photons of a cell share one responsibility vector, so an E-step costs one
// evaluation per cell-Gaussian pair and the M-step reads only cell statistics. Pairs whose
// Gaussian influence box misses the cell's bounds are culled through a BVH, so an iteration
// costs O(M (log k + candidates)) rather than O(M k). The free energy F computed here is a
// lower bound on the weighted log-likelihood Σ_p w_p log p(x_p).
#pragma once
#include <cstdint>
#include <vector>

#include "box_bvh.h"
#include "cells.h"
#include "gmm_file.h"

namespace vp {

struct EmOptions {
    bool cull = true;             // false: every cell sees every Gaussian (exact, O(M k))
    double cull_sigma = 3.5;      // influence box half-extent r_c, in standard deviations
    double cull_nats = 10;         // drop a pair whose log term is this far below the cell's best
    double cov_floor = 0;         // smallest covariance eigenvalue allowed (absolute, length²)
    double max_condition = 1e6;   // largest eigenvalue ratio allowed (float32 files stay SPD)
    double dead_fraction = 1e-9;  // R_s below this fraction of the total weight: dead
    bool reseed = true;           // re-seed dead components by splitting a heavy broad one
};

struct EmComponent {
    dvec3 mean{0.0};
    Sym3 cov = Sym3::identity();
    double weight = 0;   // π_s
    dvec3 power{0.0};    // RGB flux [W] from the last M-step's responsibilities
    bool alive = true;
    // Derived by Mixture::prepare().
    Sym3 prec;
    double log_norm = 0;  // log π_s − ½ (3 log 2π + log|Σ_s|)
};

// What the E-step reads of a component, packed (80 bytes) for the cache.
struct EvalTerm {
    dvec3 mean{0.0};
    Sym3 prec;
    double log_norm = 0;
};

class Mixture {
public:
    std::vector<EmComponent> c;
    std::vector<EvalTerm> eval;  // per component, by prepare()
    BoxBvh bvh;              // over the influence boxes of the live components
    std::vector<Box> boxes;  // the influence box of each component (empty if dead)

    static Mixture from_gaussians(const std::vector<Gaussian> &g);
    std::vector<Gaussian> to_gaussians() const;
    // Precisions, normalisers, influence boxes and the BVH. Components whose covariance is
    // not positive definite or whose weight is zero are marked dead.
    void prepare(const EmOptions &opt);
    size_t live() const;
    // log Σ_s π_s N(x; μ_s, Σ_s) over all live components (exact; for tests and benchmarks).
    double log_density(const dvec3 &x) const;
};

// ⟨log π_s N_s⟩ over a cell with mean m and covariance V (§4.1).
inline double cell_log_term(const EvalTerm &g, const dvec3 &m, const Sym3 &V) {
    dvec3 d = m - g.mean;
    const Sym3 &P = g.prec;
    double tr = P.xx * V.xx + P.yy * V.yy + P.zz * V.zz +
                2.0 * (P.xy * V.xy + P.xz * V.xz + P.yz * V.yz);
    return g.log_norm - 0.5 * (P.quad(d) + tr);
}

struct IterationStats {
    double F = 0;          // the bound at the incoming parameters (E-step)
    size_t pairs = 0;      // cell-Gaussian pairs kept after culling
    size_t evaluated = 0;  // pairs evaluated (the influence boxes overlapped)
    size_t isolated = 0;   // cells no influence box reached (they saw every Gaussian)
    size_t dead = 0;       // components with no weight after the M-step
    size_t reseeded = 0;
};

// One E-step and M-step on `cut` (node indices of `tree`). `mix` must be prepared; it is
// updated and prepared again. inv_paths turns RGB power sums into flux.
IterationStats em_iteration(const CellTree &tree, const std::vector<int32_t> &cut, Mixture &mix,
                            double inv_paths, const EmOptions &opt);

// The bound F at the current parameters, without changing them.
double cut_bound(const CellTree &tree, const std::vector<int32_t> &cut, const Mixture &mix,
                 const EmOptions &opt);

// Gain in the optimal bound from replacing each cut cell by its two children (§8), computed
// under the current parameters with the parent's candidate list: F*(left) + F*(right) − F*(A)
// (≥ 0 up to round-off). Leaves get −1.
std::vector<double> refinement_gains(const CellTree &tree, const std::vector<int32_t> &cut,
                                     const Mixture &mix, const EmOptions &opt);

// Clamp the eigenvalues of a covariance to [max(floor, λ_max / max_condition), ∞): the
// constrained maximum-likelihood covariance, so the M-step still never lowers the bound.
Sym3 regularise_covariance(const Sym3 &cov, double floor, double max_condition);

// A covariance whose float32 rounding is still positive definite (for writing files).
Sym3 writable_covariance(const Sym3 &cov);

}  // namespace vp
