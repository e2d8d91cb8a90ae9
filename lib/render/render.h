// The image side of gmm-render, shared by its three volume estimators so two renders differ
// only in the estimator: pinhole eye rays (lib/camera.h) traced through specular chains
// (mirror; glass with Fresnel-weighted reflection and refraction, both followed), the
// estimator's in-scattered radiance for every medium segment, diffuse surfaces lit by
// direct light (shadow rays pass interfaces and are attenuated by the media) and by
// caustics from surface photons. Tiles run in parallel (TBB); the image is deterministic
// for a given seed whatever the thread count.
#pragma once
#include <functional>

#include "scene/accel.h"
#include "io/image.h"
#include "util/rng.h"
#include "scene/scene.h"
#include "render/surface_photons.h"
#include "render/volume_estimator.h"

namespace vp {

struct RenderOptions {
    int spp = 1;            // 1: the pixel centre; n^2: stratified jitter; else uniform jitter
    int max_depth = 8;      // specular interactions per eye path
    int light_samples = 4;  // per shading point, for area lights
    uint64_t seed = 1;
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  // crop [x0, x1) x [y0, y1); x1 < 0: whole image
    bool time_map = false;
    double min_throughput = 1e-4;  // specular branches below this are dropped
    int tile = 16;
    // Reference estimator (lib/render/path_trace.cpp): volumetric path tracing instead of the
    // volume estimator and surface photons, which are then unused (may be null).
    bool path_trace = false;
    int path_max_depth = 1000;  // interactions per path (interface crossings not counted)
    int path_rr_depth = 3;      // Russian roulette from this many interactions on
    // Final gathering: at the first diffuse hit of an eye path, this many cosine-distributed
    // gather rays (0: none) replace the global surface-photon estimate; they see the medium
    // through the volume estimator and, where they land, the direct light and every photon
    // estimate (lights themselves they skip: direct light is already sampled).
    int final_gather = 0;
};

struct RenderResult {
    Image image;     // full resolution; pixels outside the crop are 0
    Image time_map;  // seconds per pixel (when asked for)
    EstimatorStats stats;
    uint64_t samples = 0, segments = 0;  // eye samples, medium segments queried
    double seconds = 0;                  // wall clock
    double cpu_seconds = 0;  // CPU time of the process over all threads (robust on a busy machine)
};

class Renderer {
public:
    // estimator and surface may be null (no volume / no caustics).
    Renderer(const Scene &scene, const Accel &accel, const VolumeEstimator *estimator,
             const SurfacePhotonMap *surface, const RenderOptions &opt);
    // Radiance arriving along one eye ray (from the camera's medium).
    glm::dvec3 radiance(const Ray &ray, Rng &rng, EstimatorStats &stats, uint64_t &segments) const;
    // progress(done, total) in pixels.
    RenderResult render(const std::function<void(uint64_t, uint64_t)> &progress = {}) const;

    // Transmittance from o along unit d over dist, starting in `medium`: passes through
    // interface surfaces, 0 at any other surface.
    glm::dvec3 transmittance(glm::dvec3 o, const glm::dvec3 &d, double dist, int medium) const;
    // Transmittance from the spawned origin o to a sampled light point q (inside a medium,
    // o = q's viewpoint itself): aimed from o itself so that an area light's own surface
    // (it is geometry) is met only at q, and stopped a hair short of it.
    glm::dvec3 transmittance_to(const glm::dvec3 &o, const glm::dvec3 &q, bool area, int medium) const;
    // Irradiance from the lights at a surface point with unit normal n facing the viewer.
    glm::dvec3 direct_irradiance(const SurfaceHit &hit, const glm::dvec3 &n, int medium, Rng &rng) const;

    // One volumetric path-traced sample of the radiance along an eye ray (options.path_trace):
    // free-flight sampling, next-event estimation to every light with MIS (power heuristic)
    // against phase and BSDF sampling for area lights, Russian roulette.
    glm::dvec3 path_radiance(const Ray &ray, Rng &rng) const;

private:
    // Next-event estimate at p towards every light: sum of L_e f G / pdf with MIS weights;
    // surface (n, albedo) when hit, else the medium's phase function between the light's
    // direction and d_in, the eye path's direction of travel arriving at p.
    glm::dvec3 next_event(const glm::dvec3 &p, const SurfaceHit *hit, const glm::dvec3 &n, int medium,
                          const glm::dvec3 &d_in, Rng &rng) const;
    void trace(const Ray &ray, int medium, glm::dvec3 throughput, double distance, int depth, Rng &rng,
               EstimatorStats &stats, uint64_t &segments, glm::dvec3 &out, bool gather = false) const;
    const Scene &scene_;
    const Accel &accel_;
    const VolumeEstimator *estimator_;
    const SurfacePhotonMap *surface_;
    RenderOptions opt_;
    const Camera &camera_;
    int camera_medium_;
};

}  // namespace vp
