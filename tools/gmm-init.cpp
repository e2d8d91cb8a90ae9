// gmm-init: the initial guess for gmm-fit, k Gaussians moment-matched to a k-cell cut of a
// kd-tree over the photons.
#include <algorithm>
#include <cstdio>

#include "cli/tool.h"
#include "io/stream.h"
#include "fit/fit.h"
#include "util/progress.h"
#include "util/signals.h"

int main(int argc, char **argv) {
    return vp::run_tool("gmm-init", argc, argv, [&]() {
        vp::Cli cli("gmm-init",
                    "Initial guess of exactly K Gaussians for gmm-fit: a kd-tree over the photons is cut\n"
                    "into the K cells of largest weight (EM weight = mean of the RGB power) and each cell\n"
                    "becomes the Gaussian with its weight, mean, covariance and RGB flux.");
        std::string input, output = "-";
        size_t k = 0;
        uint64_t max_photons = 1u << 20, initial = 1u << 20;
        uint32_t leaf = 0, direction_split = vp::kDefaultDirectionSplitPhotons;
        auto &app = cli.app();
        app.add_option("photons", input, "Photon file ('-': stdin)")->required();
        app.add_option("-k,--components", k, "Number of Gaussians")
            ->required()
            ->default_str("")
            ->check(CLI::Range(size_t(1), size_t(1) << 26));
        app.add_option("-o,--output", output, "Output GMM file ('-': stdout)");
        app.add_option(
            "--max-photons", max_photons,
            "Stop reading once this many photons are read: whole batches, so up to one batch more; a "
            "pipe is closed then, so that photon-shoot --stream stops (0: all)");
        app.add_option("--initial-photons", initial,
                       "Photons the kd-tree is built from; later ones are binned into it (0: all)");
        app.add_option("--leaf-photons", leaf,
                       "Photons per kd-tree leaf (fewer when the input has under 2*K*LEAF photons; "
                       "0: N/(4K), at least 8)")
            ->check(CLI::Range(0u, 1u << 20));
        // The same splits as gmm-fit's tree, so that the guess is the one `gmm-fit -k` cuts: without
        // them the guess mixes directions that the joint fit must first pull apart (17 EM
        // iterations against 13 on forward-fog's 1M photons).
        app.add_option("--direction-split-photons", direction_split,
                       "Photons from an anisotropic medium: kd nodes of at most this many photons whose "
                       "directions of travel spread split on a direction axis, as gmm-fit's (0: position "
                       "only, for gmm-fit --no-joint-directions)")
            ->capture_default_str();
        cli.add_threads();
        cli.add_force();
        cli.parse(argc, argv);
        vp::refuse_aliasing({input}, {output});
        double t0 = vp::now_seconds();
        vp::PhotonFeed feed(std::make_unique<vp::PhotonFileSource>(input), max_photons);
        std::vector<vp::WeightedPoint> points;
        feed.read_points(initial ? initial : UINT64_MAX, points);
        // The k-cell cut lies near depth log2(k), where cells hold about N/k photons: leaves of
        // N/(4k) photons leave it the same for photons of equal power and cost half the build
        // of 8-photon leaves. Small inputs: finer leaves, so that K cells exist whenever K
        // distinct photons do.
        uint64_t leaf_want = leaf ? leaf : std::max<uint64_t>(8, points.size() / (4 * k));
        uint32_t leaf_used = uint32_t(std::clamp<uint64_t>(points.size() / (2 * k), 1, leaf_want));
        vp::CellTree tree;
        const bool lobes = vp::lobes_needed(feed.meta());
        tree.build(std::move(points), vp::CellTreeOptions{leaf_used, lobes, direction_split});
        feed.insert(UINT64_MAX, tree);
        if (vp::interrupted()) return 128 + vp::interrupt_signal();
        vp::check_fit_input(feed, tree);
        vp::Gmm gmm;
        gmm.components =
            vp::initial_guess(tree, k, vp::default_cov_floor(feed.lo(), feed.hi()), feed.inv_paths());
        for (auto &g : gmm.components) g.cov = vp::writable_covariance(g.cov);
        gmm.meta = vp::output_metadata(feed.meta(), nullptr);
        gmm.meta.set("photons_fitted", std::to_string(feed.volume_photons()));
        gmm.meta.set("paths_fitted", std::to_string(feed.paths()));
        gmm.meta.set("bounds", vp::bounds_string(feed.lo(), feed.hi()));
        gmm.meta.set("em_weight", "rgb-mean");
        gmm.meta.set("init", "weight-cut");
        if (lobes) gmm.meta.set("direction_split_photons", std::to_string(direction_split));
        vp::write_gmm(output, gmm, cli.common.force);
        vp::info("%zu Gaussians from %llu photons (%zu kd leaves) in %.2f s", k,
                 (unsigned long long)feed.volume_photons(), tree.leaves(), vp::now_seconds() - t0);
        return 0;
    });
}
