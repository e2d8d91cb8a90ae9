#include "fit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "error.h"
#include "progress.h"
#include "signals.h"

namespace vp {

double default_cov_floor(const glm::vec3 &lo, const glm::vec3 &hi) {
    double diag = lo.x <= hi.x ? glm::length(dvec3(hi) - dvec3(lo)) : 0.0;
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

std::vector<Gaussian> initial_guess(const CellTree &tree, size_t k, double cov_floor, double inv_paths) {
    if (tree.empty()) fail("no photon carries any power: nothing to fit");
    std::vector<int32_t> cut = weight_cut(tree, k);
    if (cut.size() < k)
        fail("%llu photons in %zu distinct cells cannot seed %zu Gaussians (use -k %zu or fewer, "
             "or more photons)",
             (unsigned long long)tree.root().s.n, cut.size(), k, cut.size());
    double W = tree.root().s.W;
    std::vector<Gaussian> g(k);
    for (size_t i = 0; i < k; ++i) {
        const CellStats &s = tree.node(cut[i]).s;
        g[i].mean = s.m;
        g[i].cov = regularise_covariance(s.cov(), cov_floor, EmOptions().max_condition);
        g[i].weight = s.W / W;
        g[i].power = s.phi * inv_paths;
    }
    return g;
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
                                 const std::vector<double> &gains, const FitOptions &opt) {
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
    size_t n = std::min(ok.size(), std::max<size_t>(1, size_t(std::ceil(opt.refine_fraction * double(cut.size())))));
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

FitResult fit_progressive(CellTree &tree, PhotonFeed *feed, double inv_paths, Mixture mix,
                          const FitOptions &opt,
                          const std::function<void(const FitProgress &)> &on_iteration) {
    if (tree.empty()) fail("no photon carries any power: nothing to fit");
    const size_t K = mix.c.size();
    if (K == 0) fail("the initial model has no components");
    EmOptions em = opt.em;
    mix.prepare(em);
    if (mix.live() == 0) fail("the initial model has no component of positive weight");
    if (feed) inv_paths = feed->inv_paths();
    double W = tree.root().s.W;
    size_t target = std::max(size_t(std::ceil(opt.beta * double(K))), opt.start_cut);
    std::vector<int32_t> cut = weight_cut(tree, target, opt.min_cell_photons);

    FitResult res;
    double F_old = -std::numeric_limits<double>::infinity();
    int it_cut = 0;
    bool final_cut = false;  // nothing to refine here: EM runs to convergence, uncapped
    double fw_at_read = std::numeric_limits<double>::quiet_NaN();
    std::string event;
    auto photons = [&]() { return feed ? feed->photons() : tree.root().s.n; };
    while (true) {
        if (interrupted()) {
            res.stop = FitStop::Interrupted;
            break;
        }
        if (opt.time_limit > 0 && now_seconds() - opt.start >= opt.time_limit) {
            res.stop = FitStop::TimeLimit;
            break;
        }
        if (res.iterations >= opt.max_iterations) {
            res.stop = FitStop::IterationLimit;
            break;
        }
        // With fewer cells than components, dead components have nowhere to live.
        em.reseed = opt.em.reseed && cut.size() >= 2 * K;
        IterationStats st = em_iteration(tree, cut, mix, inv_paths, em);
        ++res.iterations;
        ++it_cut;
        double fw = st.F / W;
        if (on_iteration) {
            FitProgress p;
            p.iteration = res.iterations;
            p.cut_cells = cut.size();
            p.bound_per_weight = fw;
            p.live = mix.live();
            p.photons = photons();
            p.elapsed = now_seconds() - opt.start;
            p.pairs = st.pairs;
            p.evaluated = st.evaluated;
            p.isolated = st.isolated;
            p.note = event;
            if (st.reseeded) p.note += (p.note.empty() ? "" : ", ") + strprintf("reseeded %zu", st.reseeded);
            on_iteration(p);
        }
        event.clear();
        bool converged = it_cut >= 2 && st.reseeded == 0 && fw - F_old < opt.eps_em;
        bool capped = !final_cut && it_cut >= opt.max_iterations_per_cut;
        F_old = fw;
        if (!converged && !capped) continue;

        std::vector<double> gains = refinement_gains(tree, cut, mix, em);
        RefineDecision d = decide_refinement(tree, cut, gains, opt);
        bool can_read = feed && !feed->exhausted() &&
                        !(opt.time_limit > 0 && now_seconds() - opt.start >= opt.time_limit);
        auto read_more = [&]() {
            uint64_t got = feed->insert(std::max<uint64_t>(feed->photons(), 1), tree);
            if (got == 0) return false;
            W = tree.root().s.W;
            inv_paths = feed->inv_paths();
            ++res.photon_rounds;
            event = strprintf("photons +%llu", (unsigned long long)got);
            it_cut = 0;
            final_cut = false;
            F_old = -std::numeric_limits<double>::infinity();
            return true;
        };
        // The refinements wanted lack photons: read more of them into the cells.
        if (can_read && d.blocked_gain / W > opt.eps_refine && d.blocked_gain > d.eligible_gain) {
            fw_at_read = fw;
            if (read_more()) continue;
        }
        if (d.eligible_gain / W > opt.eps_refine && !d.chosen.empty()) {
            cut = split_cells(tree, cut, d.chosen);
            ++res.refinements;
            event = strprintf("refined %zu cells (gain %.2e, blocked %.2e)", d.chosen.size(),
                              d.eligible_gain / W, d.blocked_gain / W);
            it_cut = 0;
            final_cut = false;
            F_old = -std::numeric_limits<double>::infinity();
            continue;
        }
        if (!converged) {  // nothing left to refine: converge on this cut
            final_cut = true;
            continue;
        }
        // Converged: more photons while they still move the bound per unit weight.
        if (can_read && (std::isnan(fw_at_read) || std::fabs(fw - fw_at_read) > opt.eps_photons)) {
            fw_at_read = fw;
            if (read_more()) continue;
        }
        res.stop = FitStop::Converged;
        break;
    }
    if (res.iterations == 0) res.stop = res.stop == FitStop::Converged ? FitStop::NoIteration : res.stop;
    res.bound_per_weight = cut_bound(tree, cut, mix, em) / W;
    res.weight = W;
    res.cut_cells = cut.size();
    res.photons = photons();
    res.paths = feed ? feed->paths() : 0;
    res.mix = std::move(mix);
    return res;
}

CellTree build_cells(PhotonFeed &feed, uint64_t initial, const CellTreeOptions &opt) {
    std::vector<WeightedPoint> pts;
    feed.read_points(initial ? initial : std::numeric_limits<uint64_t>::max(), pts);
    CellTree tree;
    tree.build(std::move(pts), opt);
    return tree;
}

Metadata output_metadata(const Metadata &photons, const Metadata *init, const char *tool, int argc,
                         char **argv) {
    Metadata m;
    for (const char *key : {"scene", "units"})
        if (auto v = photons.get(key)) m.set(key, *v);
    std::vector<std::string> chain;
    if (init) chain = init->get_all("pg");
    for (const auto &line : photons.get_all("pg"))
        if (std::find(chain.begin(), chain.end(), line) == chain.end()) chain.push_back(line);
    for (const auto &line : chain) m.add("pg", line);
    m.add_provenance(tool, argc, argv);
    return m;
}

std::string bounds_string(const glm::vec3 &lo, const glm::vec3 &hi) {
    return strprintf("%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
}

}  // namespace vp
