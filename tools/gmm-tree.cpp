// gmm-tree: build the level-of-detail hierarchy over a fitted GMM (docs/method.md §9, §9.4).
#include <cstdio>
#include <unistd.h>

#include "cli/tool.h"
#include "io/stream.h"
#include "util/error.h"
#include "tree/hierarchy.h"
#include "util/progress.h"

int main(int argc, char **argv) {
    return vp::run_tool("gmm-tree", argc, argv, [&]() {
        vp::Cli cli("gmm-tree",
                    "Build a full binary tree over the Gaussians of a GMM file: rounds of pairing\n"
                    "components of small symmetric KL divergence among near neighbours, each pair\n"
                    "replaced by its moment-matched merge, until one root remains; every node gets a\n"
                    "conservative box outside which the subtree gives any ray less than a radiance\n"
                    "threshold. Leaves keep the GMM's order. '-' reads stdin / writes stdout.");
        std::string input = "-", output = "-", cost = "kl";
        vp::HierarchyOptions opt;
        auto &app = cli.app();
        app.add_option("input", input, "GMM file ('-': stdin)");
        app.add_option("-o,--output", output, "Output GMM-tree file ('-': stdout)");
        app.add_option("-k,--neighbours", opt.neighbours,
                       "Candidate partners per node and round: its nearest means")
            ->check(CLI::Range(1, 256));
        app.add_option("--cost", cost,
                       "Pairing cost: kl (symmetric KL divergence) or weighted-kl "
                       "(times w1 w2 / (w1 + w2), w = EM weight)")
            ->check(CLI::IsMember({"kl", "weighted-kl"}));
        app.add_option("--eps-radiance", opt.eps_radiance,
                       "Radiance threshold of the boxes [W m^-2 sr^-1]; 0: --eps-relative times the "
                       "mixture's mean chord radiance")
            ->check(CLI::NonNegativeNumber);
        app.add_option("--eps-relative", opt.eps_relative,
                       "Threshold relative to the mean chord radiance 4 f P / S of the total power P "
                       "spread over the box of the components' 2-sigma extents (surface S)")
            ->check(CLI::PositiveNumber);
        app.add_option("--min-sigmas", opt.min_sigmas, "Smallest box half-extent, in standard deviations")
            ->check(CLI::PositiveNumber);
        app.add_option("--max-sigmas", opt.max_sigmas,
                       "Largest box half-extent, in standard deviations (exp(-max^2/2) of the peak "
                       "is the most a clamped box can lose)")
            ->check(CLI::PositiveNumber);
        cli.add_threads();
        cli.add_force();
        cli.parse(argc, argv);
        vp::refuse_aliasing({input}, {output});
        if (opt.max_sigmas < opt.min_sigmas) vp::fail("--max-sigmas must be at least --min-sigmas");
        if (input == "-" && isatty(STDIN_FILENO)) throw vp::UsageError("no input file");
        // Before the build, which can take minutes, as gmm-render does.
        if (output == "-" && isatty(STDOUT_FILENO) && !cli.common.force)
            vp::fail(
                "refusing to write binary data to a terminal before building the tree (use -o FILE or "
                "--force)");
        opt.cost = cost == "kl" ? vp::PairCost::SymmetricKl : vp::PairCost::WeightedKl;
        double t0 = vp::now_seconds();
        vp::Gmm gmm = vp::read_gmm(input);
        vp::info("%s: %zu components", input == "-" ? "(stdin)" : input.c_str(), gmm.components.size());
        vp::HierarchyStats st;
        vp::Progress bar("tree", gmm.components.size() > 1 ? gmm.components.size() - 1 : 1, "merges");
        vp::GmmTree tree;
        try {
            tree = vp::build_hierarchy(gmm, opt, &st, [&](uint64_t d, uint64_t) { bar.set(d); });
        } catch (const vp::Error &e) {
            vp::fail("%s: %s", input == "-" ? "(stdin)" : input.c_str(), e.what());
        }
        bar.done(vp::strprintf("%u rounds, depth %u", st.rounds, st.depth));
        tree.meta.set("tree_pairing", cost == "kl" ? "symmetric-kl" : "weighted-symmetric-kl");
        tree.meta.set("tree_neighbours", std::to_string(opt.neighbours));
        tree.meta.set("tree_merge_weight", "em-weight");
        tree.meta.set("eps_l", vp::strprintf("%.9g", st.eps_radiance));
        tree.meta.set("tree_box_sigmas", vp::strprintf("%g..%g", opt.min_sigmas, opt.max_sigmas));
        tree.meta.set("tree_rounds", std::to_string(st.rounds));
        tree.meta.set("tree_depth", std::to_string(st.depth));
        tree.meta.set("tree_seconds", vp::strprintf("%.3f", st.build_seconds));
        tree.meta.add_provenance();
        vp::write_gmm_tree(output, tree, cli.common.force);
        vp::info("%zu nodes, eps_radiance %.3g, %.2f s", tree.nodes.size(), st.eps_radiance,
                 vp::now_seconds() - t0);
        return 0;
    });
}
