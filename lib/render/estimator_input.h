// gmm-render's input: the volume estimator chosen by the file's kind (its magic bytes):
// a GMM tree renders with level of detail, a plain GMM by brute force, photons with the
// beam radiance estimate, photon beams with the beam x beam 1D estimator.
#pragma once
#include <functional>
#include <memory>
#include <string>

#include "render/beams.h"
#include "render/bre.h"
#include "io/format_common.h"
#include "render/lod.h"

namespace vp {

struct EstimatorConfig {
    LodOptions lod;
    bool no_lobes = false;  // Gaussians: drop their direction lobes (the isotropic approximation)
    BreOptions bre;
    BeamOptions beams;
};

struct LoadedEstimator {
    std::unique_ptr<VolumeEstimator> estimator;
    FileKind kind = FileKind::Unknown;
    Metadata meta;               // the input's metadata (provenance chain included)
    size_t count = 0;            // Gaussians (leaves), volume photons or beams
    bool lobes = false;          // some Gaussian has a directional lobe (kappa > 0)
    double load_seconds = 0;     // reading the file
    double prepare_seconds = 0;  // BRE radii and BVH, or preparing the Gaussians
};

// Throws Error "PATH: ..." for unreadable or unsuitable input. progress(done, total)
// reports the BRE radius computation.
LoadedEstimator load_estimator(const std::string &path, const EstimatorConfig &cfg,
                               const std::function<void(uint64_t, uint64_t)> &progress = {});

}  // namespace vp
