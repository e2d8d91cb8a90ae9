// The one thing gmm-render's three estimators differ in: the in-scattered radiance that a
// homogeneous medium segment of an eye ray sends back toward its origin,
//
//   L(segment) = ∫_0^length exp(-sigma_t t) f(theta) rho(o + t d) dt,
//
// with rho the flux density of scattering events (docs/method.md §2.2). Everything else (eye
// paths, surfaces, image) is shared, so two renders differ only here.
#pragma once
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "util/linalg.h"

namespace vp {

struct MediumSegment {
    glm::dvec3 o{0.0}, d{0, 0, 1};  // segment start and unit direction (toward the scene)
    double length = 0;              // may be +infinity
    glm::dvec3 sigma_t{0.0};        // extinction per RGB channel [1/m]
    double g = 0;                   // the medium's HG asymmetry (0: isotropic phase function)
    // For level of detail: eye-path length from the camera to o (the pixel footprint grows
    // with it; kUnknownFootprint once the path has bounced off a mirror or through glass) and
    // the max-channel throughput from the camera to o.
    double distance = 0;
    double throughput = 1;
};

// A pixel's footprint behind a specular bounce is not its path length times the pixel's
// angle: a curved mirror or a glass ball focuses or spreads it (seen through a ball lens, a
// Gaussian a quarter pixel wide by path length can cover many pixels). Eye paths carry this
// instead, and level of detail then takes no node for its size (docs/method.md §11.3).
constexpr double kUnknownFootprint = -std::numeric_limits<double>::infinity();

struct EstimatorStats {
    uint64_t nodes = 0;      // tree or BVH nodes visited
    uint64_t integrals = 0;  // Gaussian integrals or photon kernels evaluated
    EstimatorStats &operator+=(const EstimatorStats &o) {
        nodes += o.nodes;
        integrals += o.integrals;
        return *this;
    }
};

// One piece of constant extinction of an eye ray through a grid medium: [t0, t1] along the ray.
struct MediumPiece {
    double t0, t1;
    glm::dvec3 sigma_t;
    glm::dvec3 transmittance;  // across the piece
};

// For an estimator that answers a run of pieces at once: the throughput at each piece's start
// into `before` (a per-thread buffer of the caller's), throughput carried across the whole
// run. Returns how many pieces come before it drops to 0, the ones worth a query.
inline size_t throughputs_before(const std::vector<MediumPiece> &pieces, glm::dvec3 &throughput,
                                 std::vector<glm::dvec3> &before) {
    before.resize(pieces.size());
    size_t n = 0;
    for (size_t j = 0; j < pieces.size(); ++j) {
        before[j] = throughput;
        if (max_channel(throughput) > 0) n = j + 1;
        throughput *= pieces[j].transmittance;
    }
    return n;
}

class VolumeEstimator {
public:
    virtual ~VolumeEstimator() = default;
    // Thread-safe.
    virtual glm::dvec3 radiance(const MediumSegment &s, EstimatorStats &stats) const = 0;
    virtual std::string name() const = 0;
    // A grid medium along one ray (ray: origin, direction, g and distance; pieces in order):
    // adds to out each piece's radiance seen through throughput, which it multiplies by each
    // piece's transmittance in turn. Returns the pieces queried. This default asks radiance()
    // piece by piece; an estimator may answer the whole run at once (photon beams: one BVH
    // walk instead of one per piece), equal up to rounding.
    virtual uint64_t add_pieces(const MediumSegment &ray, const std::vector<MediumPiece> &pieces,
                                glm::dvec3 &throughput, glm::dvec3 &out, EstimatorStats &stats) const {
        uint64_t n = 0;
        for (const MediumPiece &p : pieces) {
            if (max_channel(throughput) > 0) {
                MediumSegment s = ray;
                s.o = p.t0 == 0 ? ray.o : ray.o + p.t0 * ray.d;
                s.length = p.t1 - p.t0;
                s.sigma_t = p.sigma_t;
                s.distance = ray.distance + p.t0;
                s.throughput = max_channel(throughput);
                out += throughput * radiance(s, stats);
                ++n;
            }
            throughput *= p.transmittance;
        }
        return n;
    }
};

}  // namespace vp
