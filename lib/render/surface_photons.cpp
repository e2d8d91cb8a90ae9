#include "render/surface_photons.h"

#include <cmath>

#include "render/bre.h"

namespace vp {

SurfacePhotonMap::SurfacePhotonMap(const PhotonSet &set, const SurfacePhotonOptions &opt) : opt_(opt) {
    const float scale = float(set.flux_scale());
    for (const Photon &p : set.photons)
        if (p.flags & kPhotonSurface) {
            pos_.push_back(p.pos);
            power_.push_back(p.power * scale);
            dir_.push_back(p.dir);
        }
    kd_ = PointKdTree(pos_, 8);
}

glm::dvec3 SurfacePhotonMap::irradiance(const glm::dvec3 &p, const glm::dvec3 &n) const {
    if (pos_.empty() || opt_.k == 0) return glm::dvec3(0.0);
    thread_local std::vector<PointKdTree::Neighbour> nb;
    float max2 = opt_.max_radius > 0 ? float(opt_.max_radius * opt_.max_radius)
                                     : std::numeric_limits<float>::infinity();
    kd_.knn(glm::vec3(p), opt_.k, nb, max2);
    if (nb.empty()) return glm::dvec3(0.0);
    // The radius is the k-th distance (or the limit); photons at the rim weigh nothing.
    double r2 = nb.size() == opt_.k ? double(nb.back().dist2) : double(max2);
    if (!(r2 > 0) || std::isinf(r2)) return glm::dvec3(0.0);
    glm::dvec3 e(0.0);
    for (const auto &x : nb) {
        if (glm::dot(glm::dvec3(dir_[x.index]), n) >= 0) continue;  // arrived from the other side
        e += glm::dvec3(power_[x.index]) * biweight_2d(double(x.dist2) / r2);
    }
    return e / r2;
}

}  // namespace vp
