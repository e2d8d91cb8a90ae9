// Accelerated EM on a cut of cells (Verbeek, Nunnink & Vlassis 2006; docs/method.md §5, §6,
// §8.3, §15): all photons of a cell share one responsibility vector, so an E-step costs one
// evaluation per cell-Gaussian pair and the M-step reads only cell statistics. Pairs whose
// Gaussian influence box misses the cell's bounds are culled through a BVH, so an iteration
// costs O(M (log k + candidates)) rather than O(M k). The free energy F computed here is a
// lower bound on the weighted log-likelihood Σ_p w_p log p(x_p).
#pragma once
#include <cstdint>
#include <vector>

#include "util/box_bvh.h"
#include "fit/cells.h"
#include "io/gmm_file.h"

namespace vp {

struct TemporalPrior;

struct EmOptions {
    bool cull = true;             // false: every cell sees every Gaussian (exact, O(M k))
    double cull_sigma = 3;        // influence box half-extent r_c, in standard deviations
    double cull_nats = 8;         // drop a pair whose log term is this far below the cell's best
    double cov_floor = 0;         // smallest covariance eigenvalue allowed (absolute, length²)
    double max_condition = 1e6;   // largest eigenvalue ratio allowed (float32 files stay SPD)
    double dead_fraction = 1e-9;  // R_s below this fraction of the total weight: dead
    bool reseed = true;           // re-seed dead components by splitting a heavy broad one
    // Fit the direction lobes (docs/method.md §2.4). Off for photons from isotropic media, whose
    // lobes no renderer reads: the E-step then accumulates 13 sums a pair instead of 32.
    bool lobes = true;
    // With lobes: EM over position and direction of travel (docs/method.md §2.4). A Gaussian's
    // log term for a cell adds ⟨log vMF(ω; μ_s, κ_s)⟩ over the cell's photons, which is linear
    // in their mean direction, so Gaussians at one place can specialise by direction.
    bool joint_directions = true;
    bool joint() const { return lobes && joint_directions; }  // the joint term in effect
    const TemporalPrior *prior = nullptr;  // MAP EM towards a previous frame's fit (docs/method.md §14.2)
};

struct EmComponent {
    glm::dvec3 mean{0.0};
    Sym3 cov = Sym3::identity();
    double weight = 0;       // π_s
    glm::dvec3 power{0.0};   // RGB flux [W] from the last M-step's responsibilities
    Lobe lobe, direct_lobe;  // incident directions (Gaussian), from the responsibilities'
    double direct = 0;       // Σ w d, Σ w d dᵀ over all and over the direct photons
    bool alive = true;
    // Derived by Mixture::prepare().
    Sym3 prec;
    double log_norm = 0;  // log π_s − ½ (3 log 2π + log|Σ_s|)
};

// What the E-step reads of a component, packed for the cache. Coordinates are relative to
// the mixture's origin (the scene centre): ⟨log π N⟩ over a cell is then
//   c + b·m' + Σ h ⊙ S',  m' = m − origin, S' = V + m' m'ᵀ,
// 9 multiplies a pair, with c = log π − ½(3 log 2π + log|Σ| + μ'ᵀPμ'), b = P μ', h = −½P
// (off-diagonals doubled). The scene centre keeps |m'|²/σ² under about 1e8 (σ is floored at
// 1e-4 of the scene diagonal), so the expansion loses no more than ~1e-8 nats.
// What the E-step reads of every candidate first, mean last (the M-step's).
struct EvalTerm {
    double c = 0;
    glm::dvec3 b{0.0};
    double h[6] = {0, 0, 0, 0, 0, 0};
    // Joint directions: ⟨log vMF⟩ over a cell of mean direction d̄ is dc + db·d̄.
    double dc = 0;         // log(κ / sinh κ): vMF over uniform
    glm::dvec3 db{0.0};    // κ μ
    glm::dvec3 mean{0.0};  // world coordinates, for the M-step
};

// A cell as the E-step sees it (relative to the mixture's origin).
struct CellTerm {
    glm::dvec3 m{0.0};
    double s[6] = {0, 0, 0, 0, 0, 0};
};

// A box as two aligned 4-float rows, for the vectorised overlap test.
struct alignas(16) PaddedBox {
    float lo[4], hi[4];
};

class Mixture {
public:
    std::vector<EmComponent> c;
    std::vector<EvalTerm> eval;      // per component, by prepare()
    glm::dvec3 origin{0.0};          // coordinates of eval terms are relative to this
    BoxBvh bvh;                      // over the influence boxes of the live components
    std::vector<uint32_t> live_ids;  // the live components, ascending (what isolated cells see)
    std::vector<PaddedBox> padded;
    bool joint = false;  // EmOptions::joint_directions in effect (set by prepare)

    static Mixture from_gaussians(const std::vector<Gaussian> &g);
    std::vector<Gaussian> to_gaussians() const;
    // Precisions, normalisers, influence boxes and the BVH. Components whose covariance is
    // not positive definite or whose weight is zero are marked dead.
    void prepare(const EmOptions &opt);
    size_t live() const;
    // log Σ_s π_s N(x; μ_s, Σ_s) over all live components (exact; for tests and benchmarks).
    double log_density(const glm::dvec3 &x) const;
};

inline CellTerm cell_term(const CellStats &st, const glm::dvec3 &origin) {
    CellTerm t;
    t.m = st.m - origin;
    Sym3 S = st.cov() + Sym3::outer(t.m);
    for (int i = 0; i < 6; ++i) t.s[i] = S.data()[i];
    return t;
}

// ⟨log π_s N_s⟩ over a cell with mean m and covariance V (docs/method.md §5.1).
inline double cell_log_term(const EvalTerm &g, const CellTerm &t) {
    return g.c + g.b.x * t.m.x + g.b.y * t.m.y + g.b.z * t.m.z + g.h[0] * t.s[0] + g.h[1] * t.s[1] +
           g.h[2] * t.s[2] + g.h[3] * t.s[3] + g.h[4] * t.s[4] + g.h[5] * t.s[5];
}

// A temporal prior (docs/method.md §14.2): the previous frame's fit as conjugate pseudo-data.
// Component s sees, besides its photons, one pseudo-cell of weight strength · π_s' · W (W the
// photons' EM weight) with the previous mean μ_s' and covariance Σ_s', assigned to s alone, and
// flux strength · Φ_s', and its flux is the average over those 1 + strength frames. So EM
// maximises the bound plus the log of a Normal-inverse-Wishart × Dirichlet prior centred on the
// previous fit, still monotonically, and chained over frames the fit is an exponential moving
// average of the frames' photons with factor strength / (1 + strength): photon noise (flicker)
// falls, at the price of lagging motion by about `strength` frames. What else was measured:
// docs/method.md §14.3.
struct TemporalPrior {
    double strength = 0;         // λ ≥ 0 (0: no prior)
    std::vector<EmComponent> c;  // indexed like the mixture; dead or π = 0: no pseudo-cell
};

struct IterationStats {
    double F = 0;           // the bound at the incoming parameters (E-step), with prior_term
    double prior_term = 0;  // the temporal prior's part of F (0 without one)
    size_t pairs = 0;       // cell-Gaussian pairs kept after culling
    size_t evaluated = 0;   // pairs evaluated (the influence boxes overlapped)
    size_t isolated = 0;    // cells no influence box reached (they saw every Gaussian)
    size_t dead = 0;        // components with no weight after the M-step
    size_t reseeded = 0;
};

// One E-step and M-step on `cut` (node indices of `tree`). `mix` must be prepared; it is
// updated and prepared again. inv_paths turns RGB power sums into flux. With opt.prior, F
// includes the prior's term (the MAP objective the iteration raises).
IterationStats em_iteration(const CellTree &tree, const std::vector<int32_t> &cut, Mixture &mix,
                            double inv_paths, const EmOptions &opt);

// The bound F at the current parameters, without changing them.
double cut_bound(const CellTree &tree, const std::vector<int32_t> &cut, const Mixture &mix,
                 const EmOptions &opt);

// Gain in the optimal bound from replacing each cut cell by its two children (docs/method.md §8.3), computed
// under the current parameters with the parent's candidate list: F*(left) + F*(right) − F*(A)
// (≥ 0 up to round-off). Leaves get −1.
std::vector<double> refinement_gains(const CellTree &tree, const std::vector<int32_t> &cut,
                                     const Mixture &mix, const EmOptions &opt);

// Over-relaxed step (Salakhutdinov & Roweis 2003): from + eta (to - from) for the means,
// covariances and weights of components live in both; a component whose extrapolated
// covariance or weight would be invalid keeps its plain EM update. Power comes from `to`.
Mixture extrapolate(const Mixture &from, const Mixture &to, double eta, const EmOptions &opt);

// Clamp the eigenvalues of a covariance to [max(floor, λ_max / max_condition), ∞): the
// constrained maximum-likelihood covariance, so the M-step still never lowers the bound.
Sym3 regularise_covariance(const Sym3 &cov, double floor, double max_condition);

// A covariance whose float32 rounding is still positive definite (for writing files).
Sym3 writable_covariance(const Sym3 &cov);

}  // namespace vp
