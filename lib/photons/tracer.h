// Light-path tracing that stores volume photons (formats/photons.md semantics):
//  * lights emit in proportion to their power (LightSampler); a light path's random numbers
//    come from its own stream Rng(seed, path index), so a path is the same whatever thread
//    traces it, and the same path index in two frames starts alike;
//  * in a medium the free-flight distance is sampled from the transmittance (for chromatic
//    media from a throughput-weighted mixture of the channels, spectral MIS); a collision
//    becomes a real scattering event after Russian roulette with survival probability
//    q = min(1, max channel of the new throughput / max channel before), which keeps the
//    expected power and, in grey media, every photon of a light at the same power;
//  * a photon is stored at every real scattering event: position, power = path throughput
//    in W after the scattering weight and roulette (light power / selection probability x
//    weights; flux = power / emitted paths), direction of travel on arrival, depth = number
//    of interactions before this one, kPhotonCaustic if an earlier interaction was specular;
//  * the new direction after a medium scattering is drawn from the medium's phase function
//    (isotropic, or Henyey-Greenstein sampled exactly), so no weight changes; surfaces: diffuse (cosine reflection), mirror,
//    dielectric (Fresnel choice of reflection or refraction), absorber (ends the path),
//    interface (passes straight through into the next medium); every surface bounce except
//    an interface crossing counts as an interaction;
//  * optionally (surface_photons) a surface photon (kPhotonSurface) is also stored at each
//    diffuse surface a path reaches after at least one interaction (medium scattering,
//    diffuse or specular bounce), with the arriving power (before the surface's albedo);
//    kPhotonCaustic marks those after a specular interaction (caustic photons), the others
//    are global photons; first hits straight from a light are not stored (renderers compute
//    direct light by next-event estimation);
//  * the surface of an area light (material Emitter) ends a path: it is black.
#pragma once
#include <cstdint>
#include <vector>

#include "scene/accel.h"
#include "scene/lights.h"
#include "io/photon_file.h"
#include "scene/scene.h"

namespace vp {

struct TraceOptions {
    uint64_t seed = 1;
    int max_depth = 10000;         // interactions per path before it is cut (<= 65535)
    bool surface_photons = false;  // also store caustic and global photons on diffuse surfaces
};

class PhotonTracer {
public:
    // The scene and accel must outlive the tracer. Throws Error if the scene emits nothing.
    PhotonTracer(const Scene &scene, const Accel &accel, const TraceOptions &opt);
    // Appends the photons of light path `path` in the order they occurred (medium and, when
    // enabled, surface photons interleaved; tell them apart by kPhotonSurface).
    void trace_path(uint64_t path, std::vector<Photon> &out) const;
    const TraceOptions &options() const { return opt_; }
    const Scene &scene() const { return scene_; }
    // The medium each light sits in (its position or centre), found once.
    int light_medium(int light) const { return light_medium_[size_t(light)]; }

private:
    const Scene &scene_;
    const Accel &accel_;
    TraceOptions opt_;
    LightSampler lights_;
    std::vector<int> light_medium_;
};

}  // namespace vp
