#include "render/surface_photons.h"

#include <cmath>

#include "render/bre.h"

namespace vp {

SurfacePhotonMap::SurfacePhotonMap(const PhotonSet &set, const SurfacePhotonOptions &opt) : opt_(opt) {
    const float scale = float(set.flux_scale());
    for (const Photon &p : set.photons)
        if (p.flags & kPhotonSurface) {
            const uint16_t bit = opt.pure_caustics ? kPhotonPureCaustic : kPhotonCaustic;
            Map &m = (p.flags & bit) ? caustic_ : global_;
            m.pos.push_back(p.pos);
            m.power.push_back(p.power * scale);
            m.dir.push_back(p.dir);
        }
    caustic_.kd = PointKdTree(caustic_.pos, 8);
    global_.kd = PointKdTree(global_.pos, 8);
}

glm::dvec3 SurfacePhotonMap::Map::irradiance(const glm::dvec3 &p, const glm::dvec3 &n, uint32_t k,
                                             double max_radius) const {
    if (pos.empty() || k == 0) return glm::dvec3(0.0);
    thread_local std::vector<PointKdTree::Neighbour> nb;
    float max2 = max_radius > 0 ? float(max_radius * max_radius) : std::numeric_limits<float>::infinity();
    kd.knn(glm::vec3(p), k, nb, max2);
    if (nb.empty()) return glm::dvec3(0.0);
    // The radius is the k-th distance (or the limit); photons at the rim weigh nothing.
    double r2 = nb.size() == k ? double(nb.back().dist2) : double(max2);
    if (!(r2 > 0) || std::isinf(r2)) return glm::dvec3(0.0);
    glm::dvec3 e(0.0);
    for (const auto &x : nb) {
        if (glm::dot(glm::dvec3(dir[x.index]), n) >= 0) continue;  // arrived from the other side
        e += glm::dvec3(power[x.index]) * biweight_2d(double(x.dist2) / r2);
    }
    return e / r2;
}

glm::dvec3 SurfacePhotonMap::irradiance(const glm::dvec3 &p, const glm::dvec3 &n) const {
    return caustic_.irradiance(p, n, opt_.k, opt_.max_radius) +
           global_.irradiance(p, n, opt_.global_k, opt_.max_radius);
}

}  // namespace vp
