#include "splat/scene_view.h"

#include "util/error.h"

namespace vp {

SplatMedium splat_medium_of(const Scene &scene) {
    SplatMedium m;
    if (scene.default_medium == kVacuum) return m;
    const Medium &med = scene.media.at(size_t(scene.default_medium));
    // The splat shaders know only homogeneous media: a grid shows at its max density (the
    // caveat below says so).
    m.sigma_t = med.grid ? med.sigma_t() * med.grid->max_density() : med.sigma_t();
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
    if (scene.default_medium != kVacuum && scene.media[size_t(scene.default_medium)].grid)
        return strprintf("%s: splats show the grid medium \"%s\" as homogeneous at its max density",
                         scene.path.c_str(), scene.media[size_t(scene.default_medium)].name.c_str());
    if (shapes == 0 && other_media == 0) return "";
    return strprintf(
        "%s: splats show the GMM seen through the default medium only; %zu shape(s)%s "
        "are not drawn",
        scene.path.c_str(), shapes, other_media ? " and the media inside shapes" : "");
}

}  // namespace vp
