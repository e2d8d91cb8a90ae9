// Indirect light on diffuse surfaces from surface photons (photon-shoot --surface-photons
// stores them where a path reaches a diffuse surface after at least one interaction, with
// the arriving power): a k-nearest-neighbour density estimate with the 2D biweight
// (Simpson) kernel 3/(pi r^2) (1 - d^2/r^2)^2, r the distance of the k-th neighbour, the same
// kernel as the beam radiance estimate and Mitsuba's photon maps. As in Mitsuba's photon
// mapper there are two maps with their own k: caustic photons (kPhotonCaustic: a specular
// bounce on the path; sharp, so a small k) and global photons (the rest: light the media
// scatter onto surfaces and diffuse interreflection; smooth, k = 120 as Mitsuba's
// globalLookupSize). Files written before global photons existed hold caustics only.
#pragma once
#include <vector>

#include "util/kdtree.h"
#include "io/photon_file.h"

namespace vp {

struct SurfacePhotonOptions {
    uint32_t k = 50;          // caustic photons per estimate
    uint32_t global_k = 120;  // global photons per estimate (0: leave global photons out)
    double max_radius = 0;    // > 0: ignore photons farther than this
    // For final gathering: the caustic map holds only pure L S+ D caustics (kPhotonPureCaustic)
    // and every other surface photon goes to the global map, so that the gather rays (which
    // see everything but the lights) and the caustic map at the gather point never count a
    // path twice.
    bool pure_caustics = false;
};

class SurfacePhotonMap {
public:
    // Uses the photons flagged kPhotonSurface; powers scaled by set.flux_scale().
    SurfacePhotonMap(const PhotonSet &set, const SurfacePhotonOptions &opt);
    // Irradiance [W/m^2] arriving at p from the side of the unit normal n (photons whose
    // direction of travel enters that side): caustic plus global estimate.
    glm::dvec3 irradiance(const glm::dvec3 &p, const glm::dvec3 &n) const;
    // The caustic estimate alone (final gathering replaces the global one).
    glm::dvec3 caustic_irradiance(const glm::dvec3 &p, const glm::dvec3 &n) const {
        return caustic_.irradiance(p, n, opt_.k, opt_.max_radius);
    }
    size_t size() const { return caustic_.pos.size() + global_.pos.size(); }
    size_t caustic_size() const { return caustic_.pos.size(); }
    size_t global_size() const { return global_.pos.size(); }

    // One k-nearest-neighbour map.
    struct Map {
        PointKdTree kd;
        std::vector<glm::vec3> pos, power, dir;  // original order of the photons
        glm::dvec3 irradiance(const glm::dvec3 &p, const glm::dvec3 &n, uint32_t k, double max_radius) const;
    };

private:
    Map caustic_, global_;
    SurfacePhotonOptions opt_;
};

}  // namespace vp
