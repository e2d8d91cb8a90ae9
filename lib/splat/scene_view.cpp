#include "splat/scene_view.h"

#include "util/error.h"

namespace vp {

SplatMedium splat_medium_of(const Scene &scene) {
    SplatMedium m;
    if (scene.default_medium == kVacuum) return m;
    m.sigma_t = scene.media.at(size_t(scene.default_medium)).sigma_t();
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
    if (shapes == 0 && other_media == 0) return "";
    return strprintf(
        "%s: splats show the GMM seen through the default medium only; %zu shape(s)%s "
        "are not drawn",
        scene.path.c_str(), shapes, other_media ? " and the media inside shapes" : "");
}

}  // namespace vp
