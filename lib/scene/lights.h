// Light sources and their emission sampling for photon tracing. Every light has an RGB
// power in watts (its total emitted flux); positions and directions are in world space
// (transforms and animation applied by the scene loader). Lights are not geometry: rays
// not hit delta lights; area lights (rectangle, sphere) are also shapes of the scene
// (material Emitter, Shape::light), which rays hit.
#pragma once
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "util/linalg.h"
#include "util/rng.h"

namespace vp {

enum class LightType {
    Point,        // isotropic point
    Spot,         // point emitting into a cone, smooth falloff at the rim
    Rectangle,    // one-sided parallelogram, cosine-weighted (Lambertian) emission
    Sphere,       // sphere surface, outward Lambertian emission
    Directional,  // collimated beam of parallel rays through a disc
};

struct Light {
    std::string name;
    LightType type = LightType::Point;
    Rgb power{1.0};                  // total emitted flux [W]
    glm::dvec3 position{0.0};        // point, spot; rectangle and sphere centre; beam disc centre
    glm::dvec3 direction{0, -1, 0};  // spot axis; directional travel direction (unit)
    // Spot: full intensity within falloff_start of the axis, smoothstep (in cos) down to
    // zero at cone_angle (pbrt-v4's spot light). Degrees, 0 < falloff_start <= cone_angle < 180.
    double cone_angle = 30, falloff_start = 25;
    glm::dvec3 edge_u{1, 0, 0}, edge_v{0, 0, 1};  // rectangle: full edges; emits along u x v
    double radius = 1;                            // sphere radius; directional beam radius

    // Radiant intensity [W/sr] of a point or spot light towards unit direction w.
    Rgb intensity(const glm::dvec3 &w) const;
    // Spot profile in [0, 1] as a function of cos(angle to the axis).
    double spot_falloff(double cos_theta) const;
    // Rectangle and sphere lights: whether the light is a surface rays can hit.
    bool is_area() const { return type == LightType::Rectangle || type == LightType::Sphere; }
    // Emitting area (rectangle: |u x v|, sphere: 4 pi r^2); 0 for delta lights.
    double area() const;
    // Radiance leaving the emitting side of an area light, power / (pi area) (Lambertian);
    // 0 for delta lights.
    Rgb radiance() const;
};

// One emitted photon: origin, unit direction, power [W] (already divided by the pdf of
// choosing the light, so powers of all emitted photons sum to the total power in expectation).
struct Emission {
    glm::dvec3 origin, dir;
    Rgb power;
    int light = -1;
};

// A spot light's cone as the cosines of its two angles: computed once per sampler, not twice
// per photon (the smoke's light paths spent 2.6% of their time in cos).
struct SpotCone {
    double c_max, c_start;  // cos(cone_angle), cos(falloff_start)
    explicit SpotCone(const Light &l);
};

// Chooses lights in proportion to their power (mean of the RGB channels), then samples an
// emitted ray from the chosen light with density proportional to its emission, so every
// emitted photon of a light carries the same power: light power / selection probability.
class LightSampler {
public:
    LightSampler() = default;
    explicit LightSampler(const std::vector<Light> &lights);
    bool empty() const { return cdf_.empty(); }
    Emission sample(Rng &rng) const;
    double probability(int light) const { return prob_[size_t(light)]; }
    Rgb total_power() const { return total_; }

private:
    const std::vector<Light> *lights_ = nullptr;
    std::vector<double> cdf_, prob_;
    std::vector<SpotCone> cones_;  // one per light
    Rgb total_{0.0};
};

// Emission sample of one light (power = the light's power, not divided by a selection pdf);
// `cone` is SpotCone(light), which a caller sampling many photons keeps.
Emission sample_light(const Light &light, const SpotCone &cone, Rng &rng);

// Light arriving at a point, for next-event estimation in renderers: a direction wi towards
// a sampled point of the light at distance dist, and `irradiance`, the irradiance [W/m^2]
// that point delivers to a surface facing wi, divided by the sampling pdf (exact for point,
// spot and directional lights). Multiply by transmittance and visibility along wi, then by
// the phase function (media) or cos * albedo / pi (diffuse surfaces). irradiance is 0 when
// the sample cannot light p (behind a one-sided light, outside a beam).
struct LightIncidence {
    glm::dvec3 wi{0.0};
    double dist = 0;
    Rgb irradiance{0.0};
};
LightIncidence sample_incidence(const Light &light, const glm::dvec3 &p, Rng &rng);

}  // namespace vp
