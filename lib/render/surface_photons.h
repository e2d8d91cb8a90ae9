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
    size_t size() const { return caustic_.kd.size() + global_.kd.size(); }
    size_t caustic_size() const { return caustic_.kd.size(); }
    size_t global_size() const { return global_.kd.size(); }

    // One k-nearest-neighbour map. A lookup first gathers every photon within a radius
    // guessed from the thread's previous lookup in this map (twice its k-th squared
    // distance; neighbouring pixels see similar densities) and keeps the k nearest by
    // (distance, index); only when that disc holds fewer than k photons, or far more than
    // needed, does it fall back to the full k-nearest-neighbour search. Both paths select
    // the same k photons and sum them in the same order (the search's, fixed by the lookup
    // point), so the estimate does not depend on the guess, the thread or the pixel order. It
    // is the plain k-NN estimate up to the rounding of a sum in another order (relative
    // differences ~1e-15; surface_photons_test.cpp checks 1e-9 against brute force).
    struct Map {
        struct Arrival {
            glm::vec3 power, dir;  // together: a lookup reads both of every photon it finds
        };
        PointKdTree kd;
        std::vector<glm::vec3> pos;     // original order of the photons; build() moves them into kd
        std::vector<Arrival> arrivals;  // original order, then tree order (kd.order()) after build()
        glm::dvec3 irradiance(const glm::dvec3 &p, const glm::dvec3 &n, uint32_t k, double max_radius) const;
        void build();
    };

private:
    Map caustic_, global_;
    SurfacePhotonOptions opt_;
};

}  // namespace vp
