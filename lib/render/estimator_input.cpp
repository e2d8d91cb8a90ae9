#include "render/estimator_input.h"

#include "util/error.h"
#include "io/gmm_file.h"
#include "io/gmm_tree_file.h"
#include "io/photon_file.h"
#include "util/progress.h"

namespace vp {

LoadedEstimator load_estimator(const std::string &path, const EstimatorConfig &cfg,
                               const std::function<void(uint64_t, uint64_t)> &progress) {
    LoadedEstimator r;
    double t0 = now_seconds();
    InputStream in(path);
    r.kind = detect_kind(in);
    try {
        switch (r.kind) {
        case FileKind::GmmTree: {
            GmmTree t = read_gmm_tree(in);
            r.load_seconds = now_seconds() - t0;
            r.meta = t.meta;
            r.count = t.leaf_count;
            if (cfg.lod.enabled) {
                r.estimator = std::make_unique<LodTree>(t, cfg.lod);
            } else {
                check_tree_structure(t, "tree");
                const std::vector<Gaussian> leaves = tree_leaves(t);
                r.estimator = std::make_unique<BruteForceGmm>(leaves, "gmm-tree-brute-force");
            }
            break;
        }
        case FileKind::Gmm: {
            Gmm g = read_gmm(in);
            r.load_seconds = now_seconds() - t0;
            r.meta = g.meta;
            r.count = g.components.size();
            r.estimator = std::make_unique<BruteForceGmm>(g.components);
            break;
        }
        case FileKind::Photons: {
            PhotonSet s = read_photons(in);
            r.load_seconds = now_seconds() - t0;
            r.meta = s.meta;
            auto bre = std::make_unique<BeamRadianceEstimate>(s, cfg.bre, progress);
            r.count = bre->photon_count();
            r.estimator = std::move(bre);
            break;
        }
        default:
            fail("not a vpgmm photons, GMM or GMM-tree file");
        }
    } catch (const FormatError &) {
        throw;  // the readers name the file already
    } catch (const Error &e) {
        fail("%s: %s", in.name().c_str(), e.what());
    }
    r.prepare_seconds = now_seconds() - t0 - r.load_seconds;
    return r;
}

}  // namespace vp
