// The fitting driver behind gmm-init and gmm-fit (docs/method.md §7, §8, §8.3, §14.1): the initial
// guess from a cut of k cells, and progressive accelerated EM: EM on a fixed cut until the
// bound per unit weight stops rising, refinement of the cut by the gain in the bound, and more
// photons read into the fixed tree when the wanted refinements lack photons.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fit/cells.h"
#include "fit/em.h"
#include "io/gmm_file.h"
#include "fit/photon_feed.h"

namespace vp {

// The covariance floor λ_floor = (1e-4 · scene diagonal)² (docs/method.md §5.4); a scene of zero extent uses a
// length scale from its position so identical photons still give a valid Gaussian.
double default_cov_floor(const glm::vec3 &lo, const glm::vec3 &hi);

// A cut of up to `target` cells: starting from the root, the cell of largest weight is split
// while allowed (not a leaf; with min_child_neff > 0, both children hold at least that many
// effective photons). Returned in node (preorder) order, so neighbouring cells are near.
std::vector<int32_t> weight_cut(const CellTree &tree, size_t target, double min_child_neff = 0);

// Exactly k Gaussians moment-matched to a k-cell weight cut: π = W_A / W, μ = m_A,
// Σ = V_A regularised, power = Φ_A · inv_paths. Throws Error if the tree has fewer than k
// distinct cells (too few photons, or too few distinct positions).
std::vector<Gaussian> initial_guess(const CellTree &tree, size_t k, double cov_floor, double inv_paths);

// -k auto (docs/method.md §7.2): the number of Gaussians chosen by photons the fit never sees.
struct AutoKOptions {
    size_t k_min = 64;  // the ladder's first rung
    size_t k_max = size_t(1) << 20;
    double min_photons = 8;  // photons per Gaussian at least: K ≤ n / min_photons
    int patience = 1;        // octaves without a better held-out score before the climb stops
};
struct KScore {
    size_t k = 0;
    double heldout = 0;  // held-out log-likelihood bound, nats per unit EM weight
};
// Climbs K = k_min · 2^i: at each rung the K Gaussians moment-matched to a K-cell weight cut
// of `tree` (initial_guess) score the held-out photons (`heldout`, a tree of one-photon
// leaves, so its bound is their log-likelihood); the climb stops `patience` octaves after the
// best score, or where photons no longer support K; then the half octaves K·2^(±1/2) around
// the best are scored too. Returns the best rung's K (the smaller on a tie); every rung scored
// goes to `ladder`, in the order scored. Deterministic.
size_t choose_k(const CellTree &tree, const CellTree &heldout, double cov_floor, const AutoKOptions &opt,
                std::vector<KScore> &ladder);

struct FitOptions {
    EmOptions em;
    double beta = 16;                    // the first EM cut has beta·k cells
    size_t start_cut = 0;                // or this many (a previous frame's final cut), if larger
    double min_cell_photons = 2;         // n_min: a cell is split only if both children have this n_eff
    double refine_fraction = 1.0;        // refine at most this fraction of the cut in one round
    double refine_gain_share = 1.0;      // the best cells carrying this share of the total gain
    double max_cells_per_component = 0;  // cut at most this many cells per Gaussian (0: no limit)
    double eps_em = 1e-3;                // EM on a cut stops when F/W rises less than this (nats)
    // The same with joint directions (EmOptions::joint_directions with lobes), whose bound
    // creeps on by about 1e-3 nats an iteration after the image has settled: on forward-fog
    // (1M photons, K = 4096) 1e-3 took 23 iterations for relMSE 0.0060, 3e-3 13 for 0.0061
    // and 1e-2 12 for 0.0061 (docs/method.md §2.4).
    double eps_em_joint = 3e-3;
    double eps_refine = 1e-4;        // refine (or read photons) only for a total gain above this
    double eps_photons = 1e-3;       // read more photons while the last read moved F/W this much
    int max_iterations_per_cut = 5;  // before trying to refine (the final cut is not capped)
    int max_iterations = 2000;
    double relax_growth = 2;  // over-relaxed EM: step factor growth per accepted step (1: off)
    double relax_max = 8;     // largest step factor
    double time_limit = 0;    // seconds since `start` (0: none); one iteration runs anyway
    double start = 0;         // now_seconds() when the tool started
};

struct FitProgress {
    int iteration = 0;
    size_t cut_cells = 0;
    double bound_per_weight = 0;  // F / W of this iteration's E-step, the prior's term left out [nats]
    double prior_per_weight = 0;  // the temporal prior's term / W (0 without one)
    size_t live = 0;
    uint64_t photons = 0;
    double elapsed = 0;
    size_t pairs = 0, evaluated = 0, isolated = 0;  // cell-Gaussian pairs kept, evaluated; lone cells
    std::string note;  // what happened before this iteration ("refined N cells", "photons +N")
};

enum class FitStop { Converged, TimeLimit, IterationLimit, Interrupted, NoIteration };
const char *fit_stop_name(FitStop s);

struct FitResult {
    Mixture mix;
    FitStop stop = FitStop::NoIteration;
    int iterations = 0;
    double bound_per_weight = 0;  // at the final parameters
    double weight = 0;            // W, the total EM weight fitted
    size_t cut_cells = 0;
    size_t refinements = 0;     // cut refinement rounds
    size_t photon_rounds = 0;   // times more photons were read
    size_t rejected_steps = 0;  // over-relaxed steps that lowered the bound and were undone
    uint64_t photons = 0, paths = 0;
};

// Runs progressive EM from `init` over `tree`. `feed` (may be null) supplies more photons and
// the flux scale; without one, inv_paths is used. on_iteration is called after every
// iteration. The fit stops early, keeping the last parameters, on interrupted(), the time
// limit or the iteration limit.
FitResult fit_progressive(CellTree &tree, PhotonFeed *feed, double inv_paths, Mixture init,
                          const FitOptions &opt,
                          const std::function<void(const FitProgress &)> &on_iteration = {});

// What gmm-init and gmm-fit refuse once the photons are binned: no photons, only surface
// photons, no power (errors naming the input); surface photons among volume ones: a warning.
void check_fit_input(const PhotonFeed &feed, const CellTree &tree);

// Whether a fit keeps direction lobes: Auto asks the photons (lobes_needed below).
enum class LobeMode { Auto, On, Off };

// A kd-tree over the first `initial` photons of the feed (whole batches; 0: all of them). Its
// nodes keep direction sums when `lobes` says so for the feed's photons, whose header is known
// only once read (opt.directions is overridden).
CellTree build_cells(PhotonFeed &feed, uint64_t initial, const CellTreeOptions &opt,
                     LobeMode lobes = LobeMode::On);

// Output metadata: the photons' keys (scene, frame, seed, units...), then the provenance
// chain: the init model's "pg" lines if any, the photons' lines not already there, and this
// tool's own line.
Metadata output_metadata(const Metadata &photons, const Metadata *init);
// Whether photons with this header need direction lobes: not when photon-shoot says its
// scene has no HG medium (phase=isotropic), since no renderer reads them then and their
// sums are most of the E-step's work (docs/method.md §2.4); unknown: yes.
bool lobes_needed(const Metadata &photons);
bool lobes_wanted(LobeMode mode, const Metadata &photons);
std::string bounds_string(const glm::vec3 &lo, const glm::vec3 &hi);

}  // namespace vp
