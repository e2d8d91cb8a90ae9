// The Beam Radiance Estimate baseline (Jarosz, Zwicker & Jensen 2008; docs/method.md §12), as
// in Mitsuba 0.x: per-photon radii from a reduced k-NN lookup extrapolated to `lookup`
// photons, a BVH over the photon spheres (boxes on the kd-tree's nodes), and a single beam
// query per medium segment with the 2D biweight kernel K2(u) = 3/pi (1 - u)^2.
#pragma once
#include <functional>
#include <vector>

#include "util/kdtree.h"
#include "io/photon_file.h"
#include "render/volume_estimator.h"

namespace vp {

enum class BreRadius {
    Mitsuba,  // r = r_k' sqrt(k/k'), k' = floor(sqrt(k)) (Mitsuba's extrapolation)
    Volume,   // r = r_k' (k/k')^(1/3) (consistent with a 3D density)
};

struct BreOptions {
    uint32_t lookup = 120;  // Mitsuba's volumeLookupSize
    BreRadius radius = BreRadius::Mitsuba;
    double radius_scale = 1.0;
    // Keep each photon's direction of travel so that segments of anisotropic media
    // (MediumSegment::g != 0) weight photons by the phase function toward the eye; 12 bytes a
    // photon, so only when the scene needs it.
    bool directions = false;
};

// The 2D biweight kernel on the unit disc, u = d^2/r^2 in [0, 1): integrates to 1.
inline double biweight_2d(double u) { return u < 1 ? 0.954929658551372 * (1 - u) * (1 - u) : 0.0; }

class BeamRadianceEstimate : public VolumeEstimator {
public:
    // Uses the volume photons of the set (surface photons are ignored); powers are scaled
    // by set.flux_scale(). progress(done, total) reports the radius computation.
    BeamRadianceEstimate(const PhotonSet &set, const BreOptions &opt,
                         const std::function<void(uint64_t, uint64_t)> &progress = {});
    glm::dvec3 radiance(const MediumSegment &s, EstimatorStats &stats) const override;
    std::string name() const override { return "bre"; }

    size_t photon_count() const { return pos_.size(); }

private:
    struct Box {
        glm::vec3 lo, hi;
    };
    PointKdTree kd_;
    std::vector<glm::vec3> pos_, power_;  // kd order; power already in flux
    std::vector<glm::vec3> dir_;          // kd order; empty unless BreOptions::directions
    std::vector<float> radius_;
    std::vector<Box> boxes_;  // per kd node
};

}  // namespace vp
