#include "render/estimator_input.h"

#include "util/error.h"
#include "io/any_file.h"
#include "util/progress.h"

namespace vp {

namespace {
void drop_lobe(Gaussian &g) {
    g.lobe = g.direct_lobe = Lobe();
    g.direct = 0;
}

void make_estimator(AnyFile &f, const EstimatorConfig &cfg,
                    const std::function<void(uint64_t, uint64_t)> &progress, LoadedEstimator &r) {
    switch (f.kind) {
    case FileKind::GmmTree:
        r.count = f.tree.leaf_count;
        for (TreeNode &n : f.tree.nodes) {
            if (cfg.no_lobes) drop_lobe(n.g);
            r.lobes |= n.g.lobe.kappa > 0 || n.g.direct > 0;
        }
        if (cfg.lod.enabled) {
            r.estimator = std::make_unique<LodTree>(f.tree, cfg.lod);
        } else {
            check_tree_structure(f.tree, "tree");
            r.estimator = std::make_unique<BruteForceGmm>(tree_leaves(f.tree), "gmm-tree-brute-force");
        }
        break;
    case FileKind::Gmm:
        r.count = f.gmm.components.size();
        for (Gaussian &g : f.gmm.components) {
            if (cfg.no_lobes) drop_lobe(g);
            r.lobes |= g.lobe.kappa > 0 || g.direct > 0;
        }
        r.estimator = std::make_unique<BruteForceGmm>(f.gmm.components);
        break;
    case FileKind::Beams: {
        auto beams = std::make_unique<PhotonBeams>(f.beams, cfg.beams);
        r.count = beams->beam_count();
        r.estimator = std::move(beams);
        break;
    }
    default: {
        auto bre = std::make_unique<BeamRadianceEstimate>(f.photons, cfg.bre, progress);
        r.count = bre->photon_count();
        r.estimator = std::move(bre);
        break;
    }
    }
}
}  // namespace

LoadedEstimator load_estimator(const std::string &path, const EstimatorConfig &cfg,
                               const std::function<void(uint64_t, uint64_t)> &progress) {
    LoadedEstimator r;
    double t0 = now_seconds();
    InputStream in(path);
    try {
        AnyFile f = read_any(in, {FileKind::Photons, FileKind::Gmm, FileKind::GmmTree, FileKind::Beams});
        r.load_seconds = now_seconds() - t0;
        r.kind = f.kind;
        r.meta = f.meta();
        make_estimator(f, cfg, progress, r);
    } catch (const FormatError &) {
        throw;  // the readers name the file already
    } catch (const Error &e) {
        fail("%s: %s", in.name().c_str(), e.what());
    }
    r.prepare_seconds = now_seconds() - t0 - r.load_seconds;
    return r;
}

}  // namespace vp
