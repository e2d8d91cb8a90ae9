#include "splat/scene_view.h"

#include "util/error.h"

namespace vp {

SplatMedium splat_medium_of(const Scene &scene) {
    SplatMedium m;
    if (scene.default_medium == kVacuum) return m;
    const Medium &med = scene.media.at(size_t(scene.default_medium));
    // A grid's sigma_t is per unit density; each Gaussian takes its transmittance and its
    // local extinction from the grid per frame (SplatLocal).
    m.sigma_t = med.sigma_t();
    if (med.grid && !med.grid->empty()) m.grid = med.grid;
    m.g = med.g;
    if (scene.default_region) {
        m.bounded = true;
        m.box_min = scene.region_lo;
        m.box_max = scene.region_hi;
    }
    return m;
}

std::string splat_scene_caveat(const Scene &scene) {
    size_t shapes = scene.shapes.size() - (scene.default_region ? 1 : 0);
    size_t other_media = 0;
    for (size_t i = 0; i < scene.media.size(); ++i) other_media += int(i) != scene.default_medium;
    std::string grid;
    if (scene.default_medium != kVacuum && scene.media[size_t(scene.default_medium)].grid)
        grid = strprintf(
            "%s: the grid medium \"%s\" attenuates each splat by the grid's transmittance "
            "along the ray to its mean, with the density linear across the Gaussian "
            "(docs/method.md §13.10)",
            scene.path.c_str(), scene.media[size_t(scene.default_medium)].name.c_str());
    if (shapes == 0 && other_media == 0) return grid;
    return (grid.empty() ? "" : grid + "\n") +
           strprintf(
               "%s: splats show the GMM seen through the default medium only; %zu shape(s)%s "
               "are not drawn",
               scene.path.c_str(), shapes, other_media ? " and the media inside shapes" : "");
}

}  // namespace vp
