#include "fit/fit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "util/log.h"
#include "util/error.h"
#include "util/progress.h"
#include "util/signals.h"

namespace vp {

double default_cov_floor(const glm::vec3 &lo, const glm::vec3 &hi) {
    double diag = lo.x <= hi.x ? glm::length(glm::dvec3(hi) - glm::dvec3(lo)) : 0.0;
    if (!(diag > 0)) {
        double mag = std::max({std::fabs(double(lo.x)), std::fabs(double(lo.y)), std::fabs(double(lo.z))});
        diag = std::max(1e-3 * mag, 1e-3);
    }
    double f = 1e-4 * diag;
    return f * f;
}

std::vector<int32_t> weight_cut(const CellTree &tree, size_t target, double min_child_neff) {
    std::vector<int32_t> cut;
    if (tree.nodes().empty() || target == 0) return cut;
    using Item = std::pair<double, int32_t>;  // (W, −index): heaviest first, then lowest index
    std::priority_queue<Item> heap;
    heap.push({tree.root().s.W, 0});
    auto splittable = [&](int32_t i) {
        const CellNode &c = tree.node(i);
        if (c.leaf()) return false;
        if (min_child_neff <= 0) return true;
        return tree.node(c.left(i)).s.n_eff() >= min_child_neff &&
               tree.node(c.right).s.n_eff() >= min_child_neff;
    };
    while (!heap.empty() && heap.size() + cut.size() < target) {
        int32_t i = -heap.top().second;
        heap.pop();
        if (!splittable(i)) {
            cut.push_back(i);
            continue;
        }
        const CellNode &c = tree.node(i);
        heap.push({tree.node(c.left(i)).s.W, -c.left(i)});
        heap.push({tree.node(c.right).s.W, -c.right});
    }
    while (!heap.empty()) {
        cut.push_back(-heap.top().second);
        heap.pop();
    }
    std::sort(cut.begin(), cut.end());
    return cut;
}

namespace {
// The Gaussians moment-matched to the cells of `cut` (initial_guess, once the cut is known).
std::vector<Gaussian> guess_from_cut(const CellTree &tree, const std::vector<int32_t> &cut, double cov_floor,
                                     double inv_paths) {
    const double W = tree.root().s.W;
    std::vector<Gaussian> g(cut.size());
    for (size_t i = 0; i < cut.size(); ++i) {
        const CellStats &s = tree.node(cut[i]).s;
        g[i].mean = s.m;
        g[i].cov = regularise_covariance(s.cov(), cov_floor, EmOptions().max_condition);
        g[i].weight = s.W / W;
        g[i].power = s.phi * inv_paths;
        if (!tree.has_directions()) continue;  // isotropic lobes
        const DirectionSums &d = tree.directions(cut[i]);
        lobes_from_sums(s.W, d.D, d.DD, d.W0, d.D0, d.DD0, g[i].lobe, g[i].direct_lobe, g[i].direct);
    }
    return g;
}
}  // namespace

std::vector<Gaussian> initial_guess(const CellTree &tree, size_t k, double cov_floor, double inv_paths) {
    if (tree.empty()) fail("no photon carries any power: nothing to fit");
    const std::vector<int32_t> cut = weight_cut(tree, k);
    if (cut.size() < k)
        fail(
            "%llu photons in %zu distinct cells cannot seed %zu Gaussians (use -k %zu or fewer, "
            "or more photons)",
            (unsigned long long)tree.root().s.n, cut.size(), k, cut.size());
    return guess_from_cut(tree, cut, cov_floor, inv_paths);
}

size_t choose_k(const CellTree &tree, const CellTree &heldout, double cov_floor, const AutoKOptions &opt,
                std::vector<KScore> &ladder) {
    ladder.clear();
    if (tree.empty() || heldout.empty()) fail("-k auto: no photons to choose K by");
    const std::vector<int32_t> points = heldout.leaf_ids();  // its one-photon cells
    const double W = heldout.root().s.W;
    const size_t k_cap = std::min(opt.k_max, size_t(double(tree.root().s.n) / opt.min_photons));
    EmOptions em;
    em.cov_floor = cov_floor;
    // Rung e (in half octaves) scored, or false where photons cannot support its K.
    const auto score = [&](int e) {
        const size_t k = size_t(std::llround(double(opt.k_min) * std::exp2(0.5 * e)));
        if (k > k_cap) return false;
        const std::vector<int32_t> cut = weight_cut(tree, k);
        if (cut.size() < k) return false;
        Mixture mix = Mixture::from_gaussians(guess_from_cut(tree, cut, cov_floor, 0.0));
        mix.prepare(em);
        ladder.push_back({k, cut_bound(heldout, points, mix, em) / W});
        return true;
    };
    // Octaves first, then the half octaves either side of the best: the held-out score is
    // smooth in log K, and each rung costs an E-step over every held-out photon.
    int best_e = 0;
    double best = -std::numeric_limits<double>::infinity();
    for (int e = 0, since = 0; since < opt.patience && score(e); e += 2) {
        since = ladder.back().heldout > best ? 0 : since + 1;
        if (since == 0) best = ladder.back().heldout, best_e = e;
    }
    if (ladder.empty())
        fail("-k auto: %llu photons support no K of at least %zu", (unsigned long long)tree.root().s.n,
             opt.k_min);
    for (int e : {best_e - 1, best_e + 1})
        if (e >= 0) score(e);
    return std::max_element(ladder.begin(), ladder.end(),
                            [](const KScore &a, const KScore &b) {
                                return a.heldout < b.heldout || (a.heldout == b.heldout && a.k > b.k);
                            })
        ->k;
}

const char *fit_stop_name(FitStop s) {
    switch (s) {
    case FitStop::Converged: return "converged";
    case FitStop::TimeLimit: return "time-limit";
    case FitStop::IterationLimit: return "iteration-limit";
    case FitStop::Interrupted: return "interrupted";
    case FitStop::NoIteration: return "no-iteration";
    }
    return "?";
}

namespace {
struct RefineDecision {
    double eligible_gain = 0, blocked_gain = 0;
    std::vector<size_t> chosen;  // cut positions to split
};

RefineDecision decide_refinement(const CellTree &tree, const std::vector<int32_t> &cut,
                                 const std::vector<double> &gains, const FitOptions &opt, size_t budget) {
    RefineDecision d;
    std::vector<std::pair<double, size_t>> ok;
    for (size_t i = 0; i < cut.size(); ++i) {
        if (gains[i] < 0) continue;
        const CellNode &c = tree.node(cut[i]);
        bool enough = tree.node(c.left(cut[i])).s.n_eff() >= opt.min_cell_photons &&
                      tree.node(c.right).s.n_eff() >= opt.min_cell_photons;
        if (enough) {
            ok.push_back({gains[i], i});
            d.eligible_gain += gains[i];
        } else {
            d.blocked_gain += gains[i];
        }
    }
    std::sort(ok.begin(), ok.end(), [](const auto &a, const auto &b) {
        return a.first > b.first || (a.first == b.first && a.second < b.second);
    });
    // The cells carrying the given share of the total gain, at most refine_fraction of the cut.
    size_t n =
        std::min(ok.size(), std::max<size_t>(1, size_t(std::ceil(opt.refine_fraction * double(cut.size())))));
    if (budget > 0) n = std::min(n, budget > cut.size() ? budget - cut.size() : 0);
    double taken = 0;
    for (size_t j = 0; j < n && taken < opt.refine_gain_share * d.eligible_gain; ++j) {
        if (!(ok[j].first > 0)) break;
        d.chosen.push_back(ok[j].second);
        taken += ok[j].first;
    }
    std::sort(d.chosen.begin(), d.chosen.end());
    return d;
}

std::vector<int32_t> split_cells(const CellTree &tree, const std::vector<int32_t> &cut,
                                 const std::vector<size_t> &chosen) {
    std::vector<char> split(cut.size(), 0);
    for (size_t i : chosen) split[i] = 1;
    std::vector<int32_t> next;
    next.reserve(cut.size() + chosen.size());
    for (size_t i = 0; i < cut.size(); ++i) {
        if (!split[i]) {
            next.push_back(cut[i]);
            continue;
        }
        const CellNode &c = tree.node(cut[i]);
        next.push_back(c.left(cut[i]));
        next.push_back(c.right);
    }
    // Children of a preorder node lie between it and its next sibling: order is kept.
    return next;
}
}  // namespace

namespace {
// The state of one progressive fit: EM on a cut (with over-relaxed steps), and what to do when
// EM has settled on it: refine, read photons, or stop.
class ProgressiveFit {
public:
    ProgressiveFit(CellTree &tree, PhotonFeed *feed, double inv_paths, Mixture mix, const FitOptions &opt,
                   const std::function<void(const FitProgress &)> &on_iteration)
        : tree_(tree),
          feed_(feed),
          opt_(opt),
          em_(opt.em),
          on_iteration_(on_iteration),
          mix_(std::move(mix)) {
        if (tree.empty()) fail("no photon carries any power: nothing to fit");
        K_ = mix_.c.size();
        if (K_ == 0) fail("the initial model has no components");
        mix_.origin = 0.5 * (glm::dvec3(tree.root().lo) + glm::dvec3(tree.root().hi));
        mix_.prepare(em_);
        if (mix_.live() == 0) fail("the initial model has no component of positive weight");
        inv_paths_ = feed ? feed->inv_paths() : inv_paths;
        W_ = tree.root().s.W;
        size_t target = std::max(size_t(std::ceil(opt.beta * double(K_))), opt.start_cut);
        cut_ = weight_cut(tree, target, opt.min_cell_photons);
    }

    FitResult run() {
        while (!should_stop()) {
            bool settled = iterate();
            if (settled && !after_settling()) {
                res_.stop = FitStop::Converged;
                break;
            }
        }
        if (relaxed_) mix_ = std::move(plain_);  // the extrapolated step was never checked
        if (res_.iterations == 0 && res_.stop == FitStop::Converged) res_.stop = FitStop::NoIteration;
        res_.bound_per_weight = cut_bound(tree_, cut_, mix_, em_) / W_;
        res_.weight = W_;
        res_.cut_cells = cut_.size();
        res_.photons = photons();
        res_.paths = feed_ ? feed_->paths() : 0;
        res_.mix = std::move(mix_);
        return std::move(res_);
    }

private:
    uint64_t photons() const { return feed_ ? feed_->volume_photons() : tree_.root().s.n; }
    bool out_of_time() const { return opt_.time_limit > 0 && now_seconds() - opt_.start >= opt_.time_limit; }

    bool should_stop() {
        if (interrupted())
            res_.stop = FitStop::Interrupted;
        else if (res_.iterations > 0 && out_of_time())
            res_.stop = FitStop::TimeLimit;  // one runs anyway
        else if (res_.iterations >= opt_.max_iterations)
            res_.stop = FitStop::IterationLimit;
        else
            return false;
        return true;
    }

    // One EM iteration, then the over-relaxed step (Salakhutdinov & Roweis 2003): a step that
    // lowered the bound is undone in favour of the plain EM step. True when EM has settled on
    // this cut (converged, or capped before a refinement).
    bool iterate() {
        // With fewer cells than components, dead components have nowhere to live.
        em_.reseed = opt_.em.reseed && cut_.size() >= 2 * K_;
        if (opt_.relax_growth > 1) before_ = mix_;
        IterationStats st = em_iteration(tree_, cut_, mix_, inv_paths_, em_);
        ++res_.iterations;
        ++it_cut_;
        double fw = st.F / W_;
        if (relaxed_ && !(st.F >= F_accepted_)) {
            mix_ = std::move(plain_);
            eta_ = 1;
            relaxed_ = false;
            ++res_.rejected_steps;
            report(st, fw, "over-relaxed step undone");
            return false;
        }
        F_accepted_ = st.F;
        relaxed_ = false;
        if (opt_.relax_growth > 1 && it_cut_ >= 2 && st.reseeded == 0) {
            eta_ = std::min(eta_ * opt_.relax_growth, opt_.relax_max);
            plain_ = mix_;
            mix_ = extrapolate(before_, plain_, eta_, em_);
            relaxed_ = true;
        } else {
            eta_ = 1;
        }
        report(st, fw, "");
        // A re-seed moves the bound, so it defers convergence, but only for the first
        // iterations on a cut: where the cells are too coarse for K Gaussians, some die and are
        // re-seeded every iteration, and that churn must not keep EM running for ever.
        bool churn_ok = st.reseeded == 0 || it_cut_ > opt_.max_iterations_per_cut;
        const double eps = opt_.em.joint() ? opt_.eps_em_joint : opt_.eps_em;
        converged_ = it_cut_ >= 2 && churn_ok && fw - F_old_ < eps;
        bool capped = !final_cut_ && it_cut_ >= opt_.max_iterations_per_cut;
        F_old_ = fw;
        return converged_ || capped;
    }

    // EM has settled on the cut: read photons if the refinements wanted lack them, refine, or
    // converge on this cut; once converged, read photons while they still move the bound.
    // False when the fit is done.
    bool after_settling() {
        if (relaxed_) {  // decide on verified parameters: the plain step's
            mix_ = plain_;
            relaxed_ = false;
        }
        std::vector<double> gains = refinement_gains(tree_, cut_, mix_, em_);
        size_t budget = opt_.max_cells_per_component > 0
                            ? size_t(std::ceil(opt_.max_cells_per_component * double(K_)))
                            : 0;
        RefineDecision d = decide_refinement(tree_, cut_, gains, opt_, budget);
        bool can_read = feed_ && !feed_->exhausted() && !out_of_time();
        if (can_read && d.blocked_gain / W_ > opt_.eps_refine && d.blocked_gain > d.eligible_gain) {
            fw_at_read_ = F_old_;
            if (read_more()) return true;
        }
        if (d.eligible_gain / W_ > opt_.eps_refine && !d.chosen.empty()) {
            cut_ = split_cells(tree_, cut_, d.chosen);
            ++res_.refinements;
            event_ = strprintf("refined %zu cells (gain %.2e, blocked %.2e)", d.chosen.size(),
                               d.eligible_gain / W_, d.blocked_gain / W_);
            new_problem();
            return true;
        }
        if (!converged_) {  // nothing left to refine: converge on this cut, uncapped
            final_cut_ = true;
            return true;
        }
        if (can_read && (std::isnan(fw_at_read_) || std::fabs(F_old_ - fw_at_read_) > opt_.eps_photons)) {
            fw_at_read_ = F_old_;
            if (read_more()) return true;
        }
        return false;
    }

    bool read_more() {
        uint64_t got = feed_->insert(std::max<uint64_t>(feed_->photons(), 1), tree_);  // doubling
        if (got == 0) return false;
        W_ = tree_.root().s.W;
        inv_paths_ = feed_->inv_paths();
        ++res_.photon_rounds;
        event_ = strprintf("photons +%llu", (unsigned long long)got);
        new_problem();
        return true;
    }

    // The cut or the photons changed: bounds before and after are not comparable.
    void new_problem() {
        it_cut_ = 0;
        final_cut_ = false;
        F_old_ = F_accepted_ = -std::numeric_limits<double>::infinity();
        eta_ = 1;  // after_settling(), the only way here, has already dropped any relaxed step
    }

    void report(const IterationStats &st, double fw, const char *extra) {
        if (!on_iteration_) return;
        FitProgress p;
        p.iteration = res_.iterations;
        p.cut_cells = cut_.size();
        p.bound_per_weight = fw - st.prior_term / W_;
        p.prior_per_weight = st.prior_term / W_;
        p.live = mix_.live();
        p.photons = photons();
        p.elapsed = now_seconds() - opt_.start;
        p.pairs = st.pairs;
        p.evaluated = st.evaluated;
        p.isolated = st.isolated;
        p.note = event_;
        if (st.reseeded) p.note += (p.note.empty() ? "" : ", ") + strprintf("reseeded %zu", st.reseeded);
        if (*extra) p.note += (p.note.empty() ? "" : ", ") + std::string(extra);
        on_iteration_(p);
        event_.clear();
    }

    CellTree &tree_;
    PhotonFeed *feed_;
    const FitOptions &opt_;
    EmOptions em_;
    const std::function<void(const FitProgress &)> &on_iteration_;
    Mixture mix_, before_, plain_;  // current; before the last step; its plain EM result
    size_t K_ = 0;
    double inv_paths_ = 0, W_ = 0;
    std::vector<int32_t> cut_;
    FitResult res_;
    int it_cut_ = 0;
    bool final_cut_ = false, converged_ = false, relaxed_ = false;
    double F_old_ = -std::numeric_limits<double>::infinity();
    double F_accepted_ = -std::numeric_limits<double>::infinity();
    double eta_ = 1;
    double fw_at_read_ = std::numeric_limits<double>::quiet_NaN();
    std::string event_;
};
}  // namespace

FitResult fit_progressive(CellTree &tree, PhotonFeed *feed, double inv_paths, Mixture init,
                          const FitOptions &opt,
                          const std::function<void(const FitProgress &)> &on_iteration) {
    return ProgressiveFit(tree, feed, inv_paths, std::move(init), opt, on_iteration).run();
}

void check_fit_input(const PhotonFeed &feed, const CellTree &tree) {
    const std::string name = feed.name();
    if (feed.photons() == 0) fail("%s: no photons", name.c_str());
    if (feed.volume_photons() == 0)
        fail("%s: only surface photons; the model is of scattering events in media", name.c_str());
    if (feed.surface_photons())
        warn("%s: %llu surface photons skipped (the model is of scattering events in media)", name.c_str(),
             (unsigned long long)feed.surface_photons());
    if (tree.empty()) fail("%s: no photon carries any power", name.c_str());
}

CellTree build_cells(PhotonFeed &feed, uint64_t initial, const CellTreeOptions &opt, LobeMode lobes) {
    std::vector<WeightedPoint> pts;
    feed.read_points(initial ? initial : std::numeric_limits<uint64_t>::max(), pts);
    CellTreeOptions o = opt;
    o.directions = lobes_wanted(lobes, feed.meta());
    CellTree tree;
    tree.build(std::move(pts), o);
    return tree;
}

Metadata output_metadata(const Metadata &photons, const Metadata *init) {
    Metadata m;
    for (const auto &e : photons.entries())  // the photons' description (scene, frame, seed...)
        if (e.first != "pg") m.add(e.first, e.second);
    if (init) m.append_provenance_of(*init);
    m.append_provenance_of(photons);
    m.add_provenance();
    return m;
}

bool lobes_needed(const Metadata &photons) {
    auto phase = photons.get("phase");
    return !(phase && *phase == "isotropic");
}

bool lobes_wanted(LobeMode mode, const Metadata &photons) {
    return mode == LobeMode::Auto ? lobes_needed(photons) : mode == LobeMode::On;
}

std::string bounds_string(const glm::vec3 &lo, const glm::vec3 &hi) {
    return strprintf("%.9g %.9g %.9g %.9g %.9g %.9g", lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
}

}  // namespace vp
