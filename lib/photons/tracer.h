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
//  * the surface of an area light (material Emitter) ends a path: it is black;
//  * optionally (beams) every segment of the path inside a scattering medium is also kept
//    as a photon beam (formats/beams.md): start, direction, length to the collision or the
//    surface, throughput at the start (before that segment's weights), the medium's
//    coefficients. A segment that escapes to infinity (a chromatic medium with a clear
//    channel) is not kept: it stores no photon either. In a grid medium the segment is the
//    delta-tracking flight to the real collision or the surface, flagged kBeamGrid, with the
//    medium's coefficients at density 1 and the throughput before the flight's null-collision
//    weights (formats/beams.md §Grid media).
#pragma once
#include <cstdint>
#include <vector>

#include "scene/accel.h"
#include "scene/lights.h"
#include "io/beam_file.h"
#include "io/photon_file.h"
#include "scene/scene.h"

namespace vp {

struct TraceOptions {
    uint64_t seed = 1;
    int max_depth = 10000;         // interactions per path before it is cut (<= 65535)
    bool surface_photons = false;  // also store caustic and global photons on diffuse surfaces
    // Each global surface photon is stored with this probability, its power divided by it
    // (caustic photons are all stored). The draw is a hash of (seed, path, depth), not the
    // path's random stream, so the paths and every other photon are the same for any value.
    double global_fraction = 1;
};

// Where the power of traced paths went (debug statistics; trace_path fills one when given a
// pointer, at the cost of a predictable branch per event, and draws the same random numbers
// either way). For every path, up to rounding,
//   emitted + roulette_gain + reweight
//     = absorbed_surface + absorbed_medium + escaped + roulette_killed + cut,
// where roulette_killed is the throughput of paths Russian roulette ended and roulette_gain
// what it added to the survivors (divided by q), equal in expectation, and reweight what the
// spectral-MIS free-flight weights added (zero in expectation; zero in grey media). So in
// expectation power in = absorbed + escaped + cut; cut (the depth limit, directions below the
// true surface from shading normals) is zero in simple scenes, and escaped is zero in a
// closed box. All in W, summed over paths (divide by the paths for flux).
struct TraceTally {
    uint64_t paths = 0;
    Rgb emitted{0.0};
    Rgb absorbed_surface{0.0};  // diffuse albedo and specular tint losses, absorbers, light surfaces
    Rgb absorbed_medium{0.0};   // sigma_a at medium collisions
    Rgb escaped{0.0};           // left the scene
    Rgb roulette_killed{0.0}, roulette_gain{0.0}, reweight{0.0}, cut{0.0};
    TraceTally &operator+=(const TraceTally &o);
    Rgb absorbed() const { return absorbed_surface + absorbed_medium; }
    // The two sides of the identity above.
    Rgb in() const { return emitted + roulette_gain + reweight; }
    Rgb out() const { return absorbed() + escaped + roulette_killed + cut; }
};

class PhotonTracer {
public:
    // The scene and accel must outlive the tracer. Throws Error if the scene emits nothing.
    PhotonTracer(const Scene &scene, const Accel &accel, const TraceOptions &opt);
    // Appends the photons of light path `path` in the order they occurred (medium and, when
    // enabled, surface photons interleaved; tell them apart by kPhotonSurface).
    // When beams is given, the path's medium segments are appended to it in order; with a
    // tally, the path's power accounts are added to it (TraceTally).
    void trace_path(uint64_t path, std::vector<Photon> &out, std::vector<Beam> *beams = nullptr,
                    TraceTally *tally = nullptr) const;
    const TraceOptions &options() const { return opt_; }
    const Scene &scene() const { return scene_; }
    // The medium each light sits in (its position or centre), found once.
    int light_medium(int light) const { return light_medium_[size_t(light)]; }

private:
    bool keep_global(uint64_t path, int depth) const;  // TraceOptions::global_fraction's draw
    const Scene &scene_;
    const Accel &accel_;
    TraceOptions opt_;
    LightSampler lights_;
    std::vector<int> light_medium_;
    // Per medium: a grid medium's majorant blocks that a surface may reach
    // (DensityGrid::mark_blocks), for delta_track_lazy; empty for the others.
    std::vector<std::vector<uint8_t>> touched_;
};

}  // namespace vp
