// Photon beams, the beam x beam estimator with a 1D blur (Jarosz, Nowrouzezahrai, Sadeghi &
// Jensen 2011, "A Comprehensive Theory of Volumetric Radiance Estimation Using Photon Points
// and Beams", eq. for L_{b x b 1D}; SmallUPBP's bb1d). For an eye segment and a beam at
// distance u < r (the distance of the two lines, closest points at t on the eye ray and s
// on the beam, both inside their segments):
//
//   L += K1(u / r) / r * sigma_s * Phi * T_b(s) / P_b(s) * T_e(t) * f / sin(theta),
//
// K1 the 1D biweight, Phi the beam's flux at its start, T_b / P_b the transmittance along the
// beam over the probability that the tracer's sampled length reached s (formats/beams.md),
// T_e the eye ray's transmittance, f the phase function (the eye segment's medium's HG, or
// isotropic) at the angle between the beam's direction and the way to the eye, and theta the
// angle of the two lines.
// A beam in a grid medium (kBeamGrid) takes sigma_s times the grid's density at the point on
// the beam, and T_b / P_b = exp(-(sigma_t - mean sigma_t) tau(s)), tau the density integrated
// along the beam (1 in grey media): delta tracking reaches s with probability
// exp(-mean sigma_t tau(s)) (formats/beams.md §Grid media). The eye side needs nothing more:
// the renderer hands over grid media piece by piece of constant density.
#pragma once
#include <cstdint>
#include <vector>

#include "io/beam_file.h"
#include "render/volume_estimator.h"
#include "scene/medium.h"

namespace vp {

struct BeamOptions {
    double radius = 0;     // > 0: one radius for every beam; 0: per beam, from the k-NN below
    uint32_t lookup = 16;  // per-beam radius: distance to the lookup-th nearest beam midpoint
    double radius_scale = 1.0;
    // A beam is cut into pieces at most this many radii long, so that the boxes of the BVH
    // stay tight around long beams.
    double piece_radii = 8.0;
    // The scene's media, which beams in grid media (kBeamGrid) need for the density; must
    // outlive the estimator.
    const std::vector<Medium> *media = nullptr;
};

// The 1D biweight on [-1, 1], x = u / r: integrates to 1.
inline double biweight_1d(double x) {
    double a = 1 - x * x;
    return a > 0 ? 0.9375 * a * a : 0.0;
}

class PhotonBeams : public VolumeEstimator {
public:
    PhotonBeams(const BeamSet &set, const BeamOptions &opt);
    glm::dvec3 radiance(const MediumSegment &s, EstimatorStats &stats) const override;
    uint64_t add_pieces(const MediumSegment &ray, const std::vector<MediumPiece> &pieces,
                        glm::dvec3 &throughput, glm::dvec3 &out, EstimatorStats &stats) const override;
    std::string name() const override { return "beams"; }
    size_t beam_count() const { return beams_.size(); }
    double mean_radius() const;

private:
    struct Item {
        glm::vec3 lo, hi;  // box of the piece's capsule
        // The beam's start and direction, copied: most items a walk reaches are rejected by
        // these alone, without a fetch of the beam from elsewhere in memory.
        glm::vec3 start, dir;
        uint32_t beam;
        float s0, s1;  // the piece: the closest point on the beam must lie in [s0, s1)
        float tau0;    // chromatic grid beams: the density integrated along the beam to s0
    };
    struct Node {
        glm::vec3 lo, hi;
        uint32_t first = 0, count = 0;  // leaf: items [first, first + count); inner: count 0,
                                        // left child next, right child at `first`
    };
    uint32_t build(uint32_t begin, uint32_t end);
    template <class Eye>
    void gather(const glm::dvec3 &o, const glm::dvec3 &d, double length, double g, Eye &&eye,
                EstimatorStats &stats, glm::dvec3 &l) const;
    std::vector<Beam> beams_;  // power already in flux
    std::vector<float> radius_;
    std::vector<const DensityGrid *> grid_;  // per beam, null outside grid media; empty if none
    std::vector<Item> items_;
    std::vector<Node> nodes_;
};

}  // namespace vp
