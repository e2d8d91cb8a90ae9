// Caustics on diffuse surfaces from surface photons (photon-shoot --surface-photons stores
// them where a path reaches a diffuse surface after a specular interaction, with the
// arriving power): a k-nearest-neighbour density estimate with the 2D biweight kernel,
// the same kernel as the beam radiance estimate.
#pragma once
#include <vector>

#include "util/kdtree.h"
#include "io/photon_file.h"

namespace vp {

struct SurfacePhotonOptions {
    uint32_t k = 50;          // photons per estimate
    double max_radius = 0;    // > 0: ignore photons farther than this
};

class SurfacePhotonMap {
public:
    // Uses the photons flagged kPhotonSurface; powers scaled by set.flux_scale().
    SurfacePhotonMap(const PhotonSet &set, const SurfacePhotonOptions &opt);
    // Irradiance [W/m^2] arriving at p from the side of the unit normal n (photons whose
    // direction of travel enters that side).
    glm::dvec3 irradiance(const glm::dvec3 &p, const glm::dvec3 &n) const;
    size_t size() const { return pos_.size(); }

private:
    PointKdTree kd_;
    std::vector<glm::vec3> pos_, power_, dir_;  // original order of the surface photons
    SurfacePhotonOptions opt_;
};

}  // namespace vp
