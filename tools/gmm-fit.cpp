// gmm-fit: progressive accelerated EM of a Gaussian mixture to photons.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <utility>

#include "cli/tool.h"
#include "fit/fit.h"
#include "io/origin.h"
#include "io/stream.h"
#include "util/progress.h"
#include "util/signals.h"

namespace {

const char *const kAbout =
    "Fit a Gaussian mixture to photons by progressive accelerated EM. The photons are binned\n"
    "into a kd-tree of cells and EM runs on a cut of cells, refined where that raises the\n"
    "bound on the log-likelihood; when the refinements wanted lack photons, further batches\n"
    "are read from the input (a file or a pipe such as 'photon-shoot --stream'). EM weight:\n"
    "the mean of the RGB photon power; each Gaussian's RGB flux follows from the\n"
    "responsibilities, so the power of every channel is conserved. Prints one line per\n"
    "iteration on stderr. Ctrl-C writes the best model so far and exits with 130.";

struct Args {
    std::string input, init_path, output = "-";
    std::string k_spec;  // without --init: K, or "auto"
    size_t k = 0;        // Gaussians cut from the fit's own kd-tree (chosen when auto_k)
    bool auto_k = false;
    uint64_t holdout = 65536, held = 0;  // --holdout-photons, and the photons -k auto held out
    vp::AutoKOptions ko;
    std::vector<vp::KScore> ladder;
    uint64_t max_photons = 0, initial = 0;
    double time_limit = 0, temporal_prior = 0;
    vp::FitOptions fo;
    uint32_t leaf = 8;
    uint32_t direction_split = vp::kDefaultDirectionSplitPhotons;
    bool reuse_cut = true, verbose = false;
    std::string lobes = "auto";
    CLI::Option *initial_opt = nullptr, *holdout_opt = nullptr;
};

// The photons, the start, the output, and what the photons are binned into.
void add_input_options(vp::Cli &cli, Args &a) {
    auto &app = cli.app();
    app.add_option("photons", a.input, "Photon file or stream ('-': stdin)")->required();
    auto *init =
        app.add_option("--init", a.init_path, "Initial GMM: from gmm-init, or the previous frame's fit");
    // One stream then serves both the initial guess and the fit: gmm-init's guess, cut from
    // the kd-tree the fit builds anyway (docs/method.md §7).
    app.add_option("-k,--components", a.k_spec,
                   "Without --init: start from K Gaussians moment-matched to a K-cell weight cut of the "
                   "fit's own kd-tree (what gmm-init -k K gives); 'auto': the K whose cut best predicts "
                   "--holdout-photons the fit never sees")
        ->excludes(init);
    a.holdout_opt =
        app.add_option("--holdout-photons", a.holdout,
                       "With -k auto: photons set aside, first in the input, to choose K by "
                       "(default: 65536, or a quarter of a smaller input or --max-photons, at least 256)")
            ->check(CLI::Range(uint64_t(256), uint64_t(1) << 26));
    app.add_option("--k-min", a.ko.k_min,
                   "With -k auto: the smallest K tried (then octaves, and half octaves around the best)")
        ->check(CLI::Range(size_t(1), size_t(1) << 26));
    app.add_option("--k-max", a.ko.k_max, "With -k auto: the largest K allowed")
        ->check(CLI::Range(size_t(1), size_t(1) << 26));
    app.add_option("-o,--output", a.output, "Output GMM file ('-': stdout)");
    app.add_option(
        "--max-photons", a.max_photons,
        "Stop reading once this many photons are read: whole batches, so up to one batch more; a pipe "
        "is closed then, so that photon-shoot --stream stops (0: no limit)");
    // Default: 64 leaves per Gaussian, so that the tree can hold cuts finer than the
    // Gaussians' own scale (why, and what was measured: docs/method.md §8.6).
    a.initial_opt =
        app.add_option("--initial-photons", a.initial,
                       "Photons the kd-tree is built from before EM starts; more are read only when needed "
                       "(0: all of the input; default: 64 leaves per Gaussian, at least 2^20)")
            ->default_str("max(1048576, 64*K*LEAF)");
    app.add_option("--leaf-photons", a.leaf, "Photons per kd-tree leaf")->check(CLI::Range(1u, 1u << 20));
    app.add_option("--direction-split-photons", a.direction_split,
                   "With joint directions: kd nodes of at most this many photons whose directions of travel "
                   "spread split on a direction axis, so that cells separate directions (0: position only)")
        ->capture_default_str();
    app.add_option("--temporal-prior", a.temporal_prior,
                   "Pull the fit towards the --init model (the previous frame's fit) as if it were this "
                   "many times the photons (MAP EM): flicker falls, and motion lags by about this many "
                   "frames (0: off)")
        ->check(CLI::Range(0.0, 1e6));
    app.add_flag("!--no-reuse-cut", a.reuse_cut,
                 "Do not start from the init model's final cut size (metadata cut_cells)");
    app.add_flag("-v,--verbose", a.verbose, "Also print the cell-Gaussian pairs of every iteration");
    cli.add_threads();
    cli.add_force();
}

// When EM stops, how the cut is refined, and the E-step's culling.
void add_em_options(vp::Cli &cli, Args &a) {
    auto &app = cli.app();
    app.add_option("--time", a.time_limit,
                   "Stop after this many seconds (counted from the start, at least one iteration) and "
                   "write the model (0: no limit)")
        ->check(CLI::Range(0.0, 1e9));
    app.add_option("--max-iterations", a.fo.max_iterations, "EM iterations at most")
        ->check(CLI::Range(1, 1 << 30));
    app.add_option("--min-cell-photons", a.fo.min_cell_photons,
                   "Split a cell only if both halves hold this many effective photons")
        ->check(CLI::Range(1.0, 1e9));
    app.add_option("--beta", a.fo.beta, "The first EM cut has beta*K cells")->check(CLI::Range(1.0, 1e6));
    app.add_option("--refine-fraction", a.fo.refine_fraction,
                   "Split at most this fraction of the cut per round")
        ->check(CLI::Range(0.0, 1.0));
    app.add_option("--max-cells-per-gaussian", a.fo.max_cells_per_component,
                   "Refine the cut to at most this many cells per Gaussian, the cells of largest gain "
                   "first (0: no limit)")
        ->check(CLI::Range(0.0, 1e9));
    app.add_option("--refine-gain-share", a.fo.refine_gain_share,
                   "Split the cells of largest gain that together carry this share of the total gain")
        ->check(CLI::Range(0.0, 1.0));
    app.add_option("--eps", a.fo.eps_em,
                   "EM on a cut has converged when the bound per unit weight rises less "
                   "than this [nats] (default 0.003 with joint directions)")
        ->check(vp::non_negative())
        ->each([&a](const std::string &v) { a.fo.eps_em_joint = std::stod(v); });
    app.add_option("--eps-refine", a.fo.eps_refine,
                   "Refine, or read photons, only for a total gain above "
                   "this [nats per unit weight]")
        ->check(vp::non_negative());
    app.add_option("--eps-photons", a.fo.eps_photons,
                   "After convergence, read more photons while the last read moved the bound per unit "
                   "weight more than this [nats] (0: read to the end or --max-photons)")
        ->check(vp::non_negative());
    app.add_option("--max-iterations-per-cut", a.fo.max_iterations_per_cut,
                   "EM iterations on one cut before refining it (the final cut runs to convergence)")
        ->check(CLI::Range(1, 1 << 30));
    app.add_option("--cull-sigma", a.fo.em.cull_sigma, "Influence box half-extent in standard deviations")
        ->check(CLI::Range(1.0, 100.0));
    app.add_option("--cull-nats", a.fo.em.cull_nats, "Drop cell-Gaussian pairs this far below a cell's best")
        ->check(CLI::Range(1.0, 1000.0));
    app.add_option("--relax", a.fo.relax_growth,
                   "Over-relaxed EM: growth of the step factor after each accepted step (1: plain EM steps)")
        ->check(CLI::Range(1.0, 10.0));
    app.add_option("--relax-max", a.fo.relax_max, "Largest over-relaxation step factor")
        ->check(CLI::Range(1.0, 100.0));
    app.add_option("--lobes", a.lobes,
                   "Fit each Gaussian's direction lobes (what HG media render with): 'auto' unless the "
                   "photons' header says phase=isotropic (their scene has no HG medium), 'on', 'off'")
        ->check(CLI::IsMember({"auto", "on", "off"}))
        ->capture_default_str();
    app.add_flag("!--no-joint-directions", a.fo.em.joint_directions,
                 "With lobes: EM over position only (the default weighs each cell's mean direction of "
                 "travel under each Gaussian's direction lobe too, so Gaussians at one place specialise "
                 "by direction)");
}

// The initial model from --init (empty with -k: it is cut from the kd-tree once built);
// --initial-photons defaults to 64 kd leaves per Gaussian.
vp::Gmm read_init(Args &a) {
    if (a.init_path.empty() && a.k_spec.empty())
        throw vp::UsageError("give --init MODEL (from gmm-init) or -k K");
    a.auto_k = a.k_spec == "auto";
    if (!a.k_spec.empty() && !a.auto_k) {
        char *end = nullptr;
        const unsigned long long k = std::strtoull(a.k_spec.c_str(), &end, 10);
        if (a.k_spec[0] < '0' || a.k_spec[0] > '9' || *end || k < 1 || k > (1ull << 26))
            throw vp::UsageError("-k " + a.k_spec + ": a number of Gaussians in [1, 2^26], or auto");
        a.k = size_t(k);
    }
    vp::Gmm init;
    if (!a.init_path.empty()) {
        init = vp::read_gmm(a.init_path);
        if (init.components.empty()) vp::fail("%s: the model has no components", a.init_path.c_str());
    }
    // -k auto chooses K from the photons in the tree: as many as --max-photons allows, within
    // the memory a fixed K of 65536 would take anyway.
    const uint64_t k_photons = a.auto_k ? std::min<uint64_t>(a.max_photons, uint64_t(1) << 25)
                                        : uint64_t(64) * a.leaf * (a.k ? a.k : init.components.size());
    if (!a.initial_opt->count()) a.initial = std::max<uint64_t>(uint64_t(1) << 20, k_photons);
    return init;
}

// The rungs -k auto scored, "K:score ..." (metadata k_auto, and the progress line).
std::string rungs_text(const std::vector<vp::KScore> &ladder) {
    std::string out;
    for (const vp::KScore &r : ladder)
        out += vp::strprintf("%s%zu:%.6f", out.empty() ? "" : " ", r.k, r.heldout);
    return out;
}

// --holdout-photons, or by default 65536 but at most a quarter of an input known to be smaller.
uint64_t holdout_photons(Args &a, const vp::PhotonFeed &feed) {
    if (!a.holdout_opt->count())
        if (auto n = feed.photons_at_most()) a.holdout = std::clamp<uint64_t>(*n / 4, 256, a.holdout);
    return a.holdout;
}

// -k auto: K from the photons set aside before the tree was built.
size_t auto_k(Args &a, const std::vector<vp::WeightedPoint> &held, const vp::CellTree &tree,
              double cov_floor) {
    const double t0 = vp::now_seconds();
    vp::CellTree heldout;
    heldout.build(std::vector<vp::WeightedPoint>(held), vp::CellTreeOptions{1, false});
    const size_t k = vp::choose_k(tree, heldout, cov_floor, a.ko, a.ladder);
    a.held = held.size();
    vp::info("-k auto: K = %zu by %llu held-out photons (K:nats per unit weight %s), %.2f s", k,
             (unsigned long long)heldout.root().s.n, rungs_text(a.ladder).c_str(), vp::now_seconds() - t0);
    return k;
}

// One line per iteration on stderr.
std::function<void(const vp::FitProgress &)> progress_lines(const Args &a, size_t K) {
    return [&a, K](const vp::FitProgress &p) {
        std::string prior_note =
            a.temporal_prior > 0 ? vp::strprintf("  prior %+.6f", p.prior_per_weight) : "";
        vp::info("iter %4d  cells %8zu  bound %+.6f%s  live %zu/%zu  photons %llu  %.2f s%s%s", p.iteration,
                 p.cut_cells, p.bound_per_weight, prior_note.c_str(), p.live, K,
                 (unsigned long long)p.photons, p.elapsed, p.note.empty() ? "" : "  ", p.note.c_str());
        if (a.verbose)
            vp::info("           pairs kept %zu, evaluated %zu; isolated cells %zu", p.pairs, p.evaluated,
                     p.isolated);
    };
}

vp::Gmm fitted_model(const Args &a, const vp::FitResult &r, const vp::PhotonFeed &feed, const vp::Gmm &init) {
    vp::Gmm out;
    out.components = r.mix.to_gaussians();
    out.meta = vp::output_metadata(feed.meta(), a.k ? nullptr : &init.meta);
    if (a.k) out.meta.set("init", "weight-cut");
    if (a.auto_k) {
        out.meta.set("k_auto", rungs_text(a.ladder));
        out.meta.set("k_holdout_photons", std::to_string(a.held));
    }
    out.meta.set("photons_fitted", std::to_string(r.photons));
    out.meta.set("paths_fitted", std::to_string(r.paths));
    out.meta.set("bound_per_weight", vp::strprintf("%.9g", r.bound_per_weight));
    out.meta.set("iterations", std::to_string(r.iterations));
    out.meta.set("cut_cells", std::to_string(r.cut_cells));
    out.meta.set("bounds", vp::bounds_string(feed.lo(), feed.hi()));
    out.meta.set("em_weight", "rgb-mean");
    out.meta.set("fit_status", vp::fit_stop_name(r.stop));
    if (a.temporal_prior > 0) out.meta.set("temporal_prior", vp::strprintf("%g", a.temporal_prior));
    out.meta.set("lobes", a.fo.em.lobes ? "fitted" : "off");
    if (a.fo.em.lobes) {
        out.meta.set("joint_directions", a.fo.em.joint() ? "on" : "off");
        if (a.fo.em.joint()) out.meta.set("direction_split_photons", std::to_string(a.direction_split));
    }
    return out;
}

int fit(Args &a, const vp::CommonOptions &common) {
    vp::refuse_aliasing({a.input, a.init_path}, {a.output});
    vp::FitOptions &fo = a.fo;
    fo.start = vp::now_seconds();
    fo.time_limit = a.time_limit;
    vp::request_interrupt_flag();

    vp::Gmm init = read_init(a);
    vp::PhotonFeed feed(std::make_unique<vp::PhotonFileSource>(a.input), a.max_photons);
    std::vector<vp::WeightedPoint> held;
    if (a.auto_k) feed.set_aside(holdout_photons(a, feed), held);
    const vp::LobeMode lobes = a.lobes == "auto" ? vp::LobeMode::Auto
                               : a.lobes == "on" ? vp::LobeMode::On
                                                 : vp::LobeMode::Off;
    vp::CellTreeOptions cells{a.leaf};
    cells.direction_split_photons = a.fo.em.joint_directions ? a.direction_split : 0;
    vp::CellTree tree = vp::build_cells(feed, a.initial, cells, lobes);
    fo.em.lobes = tree.has_directions();
    if (a.auto_k && feed.photons() == 0 && !held.empty())
        vp::fail(
            "%s: -k auto set aside all of its %zu photons (--holdout-photons %llu): none are left to fit",
            feed.name().c_str(), held.size(), (unsigned long long)a.holdout);
    if (vp::interrupted()) {
        std::fprintf(stderr, "gmm-fit: interrupted before the first iteration; nothing written\n");
        return 128 + vp::interrupt_signal();
    }
    // The previous frame's fit is a good start (animation chains), another scene's is not.
    if (a.k_spec.empty())
        vp::check_same_origin({a.input, &feed.meta()}, {a.init_path, &init.meta}, false, common.force);
    vp::check_fit_input(feed, tree);
    if (a.auto_k) {  // K chosen, the held-out photons join the fit
        a.k = auto_k(a, held, tree, vp::default_cov_floor(feed.lo(), feed.hi()));
        feed.give_back(held, tree);
    }
    fo.em.cov_floor = vp::default_cov_floor(feed.lo(), feed.hi());
    // -k: gmm-init's guess, cut from the fit's own tree.
    if (a.k) init.components = vp::initial_guess(tree, a.k, fo.em.cov_floor, feed.inv_paths());
    vp::info("%llu photons in %zu kd leaves (depth %u), %zu Gaussians, %.2f s",
             (unsigned long long)feed.volume_photons(), tree.leaves(), tree.max_depth(),
             init.components.size(), vp::now_seconds() - fo.start);
    if (a.reuse_cut)
        if (auto c = init.meta.get("cut_cells")) fo.start_cut = std::strtoull(c->c_str(), nullptr, 10);

    vp::Mixture start = vp::Mixture::from_gaussians(init.components);
    vp::TemporalPrior prior;
    if (a.temporal_prior > 0) {
        prior.strength = a.temporal_prior;
        prior.c = start.c;
        fo.em.prior = &prior;
    }
    vp::FitResult r = vp::fit_progressive(tree, &feed, 0.0, std::move(start), fo,
                                          progress_lines(a, init.components.size()));
    if (r.iterations == 0) {
        std::fprintf(stderr, "gmm-fit: %s before the first iteration; nothing written\n",
                     vp::fit_stop_name(r.stop));
        return r.stop == vp::FitStop::Interrupted ? 128 + vp::interrupt_signal() : 1;
    }
    vp::write_gmm(a.output, fitted_model(a, r, feed, init), common.force);
    vp::info(
        "%s after %d iterations (%zu over-relaxed steps undone), %zu refinements, %zu photon reads: "
        "bound %+.6f nats per unit weight, %zu cells, %llu photons, %.2f s",
        vp::fit_stop_name(r.stop), r.iterations, r.rejected_steps, r.refinements, r.photon_rounds,
        r.bound_per_weight, r.cut_cells, (unsigned long long)r.photons, vp::now_seconds() - fo.start);
    return r.stop == vp::FitStop::Interrupted ? 128 + vp::interrupt_signal() : 0;
}

}  // namespace

int main(int argc, char **argv) {
    return vp::run_tool("gmm-fit", argc, argv, [&]() {
        vp::Cli cli("gmm-fit", kAbout);
        Args a;
        add_input_options(cli, a);
        add_em_options(cli, a);
        cli.parse(argc, argv);
        return fit(a, cli.common);
    });
}
