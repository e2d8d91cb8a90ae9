#include "scene/lights.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"
#include "util/sampling.h"

namespace vp {

namespace {
double mean(const Rgb &c) { return (c.x + c.y + c.z) / 3.0; }
double cos_deg(double deg) { return std::cos(deg * kPi / 180.0); }

double smoothstep(double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
}

// Integral of the spot profile over cos(theta) in [cos_max, 1]: the flat core contributes
// its width, the smoothstep rim half of its width.
double spot_profile_integral(const SpotCone &k) { return (1.0 - k.c_start) + 0.5 * (k.c_start - k.c_max); }

// The spot profile in [0, 1] as a function of cos(angle to the axis).
double spot_profile(const SpotCone &k, double cos_theta) {
    if (cos_theta >= k.c_start) return 1.0;
    if (cos_theta <= k.c_max) return 0.0;
    return smoothstep((cos_theta - k.c_max) / (k.c_start - k.c_max));
}

// cos(theta) with density proportional to the spot profile.
double sample_spot_cos(const SpotCone &k, Rng &rng) {
    const double c_max = k.c_max, c_start = k.c_start;
    double core = 1.0 - c_start, rim = 0.5 * (c_start - c_max);
    if (rng.uniform() * (core + rim) < core) return c_start + rng.uniform() * core;
    // Rim: density proportional to smoothstep((c - c_max) / (c_start - c_max)), by
    // rejection (acceptance 1/2); the loop is bounded in practice.
    for (int i = 0; i < 1000; ++i) {
        double x = rng.uniform();
        if (rng.uniform() < smoothstep(x)) return c_max + x * (c_start - c_max);
    }
    return c_start;
}
}  // namespace

SpotCone::SpotCone(const Light &l) : c_max(cos_deg(l.cone_angle)), c_start(cos_deg(l.falloff_start)) {}

double Light::spot_falloff(double cos_theta) const { return spot_profile(SpotCone(*this), cos_theta); }

Rgb Light::intensity(const glm::dvec3 &w) const {
    if (type == LightType::Point) return power / (4.0 * kPi);
    if (type == LightType::Spot) {
        const SpotCone k(*this);  // once for both
        return power / (2.0 * kPi * spot_profile_integral(k)) * spot_profile(k, glm::dot(w, direction));
    }
    return Rgb(0.0);
}

double Light::area() const {
    if (type == LightType::Rectangle) return glm::length(glm::cross(edge_u, edge_v));
    if (type == LightType::Sphere) return 4.0 * kPi * radius * radius;
    return 0.0;
}

Rgb Light::radiance() const {
    const double a = area();
    return a > 0 ? power / (kPi * a) : Rgb(0.0);
}

namespace {
// Photons of an area light start just off its surface, so that the light's own shape
// (it is geometry) does not catch them at t = 0; the same offset as SurfaceHit::spawn.
glm::dvec3 off_surface(const glm::dvec3 &p, const glm::dvec3 &n) {
    double scale = 1.0 + std::max({std::fabs(p.x), std::fabs(p.y), std::fabs(p.z)});
    return p + 2e-5 * scale * n;
}
}  // namespace

Emission sample_light(const Light &l, const SpotCone &cone, Rng &rng) {
    Emission e;
    e.power = l.power;
    switch (l.type) {
    case LightType::Point:
        e.origin = l.position;
        e.dir = sample_sphere(rng);
        break;
    case LightType::Spot: {
        double c = sample_spot_cos(cone, rng), s = std::sqrt(std::max(0.0, 1.0 - c * c));
        double phi = 2.0 * kPi * rng.uniform();
        e.origin = l.position;
        e.dir = Frame(l.direction).to_world({s * std::cos(phi), s * std::sin(phi), c});
        break;
    }
    case LightType::Rectangle: {
        double a = rng.uniform() - 0.5, b = rng.uniform() - 0.5;
        glm::dvec3 n = glm::normalize(glm::cross(l.edge_u, l.edge_v));
        e.origin = off_surface(l.position + a * l.edge_u + b * l.edge_v, n);
        e.dir = Frame(n).to_world(sample_cosine_hemisphere(rng));
        break;
    }
    case LightType::Sphere: {
        const double u1 = rng.uniform(), u2 = rng.uniform();
        glm::dvec3 n = sample_sphere(u2, u1);
        e.origin = off_surface(l.position + l.radius * n, n);
        e.dir = Frame(n).to_world(sample_cosine_hemisphere(rng));
        break;
    }
    case LightType::Directional: {
        glm::dvec2 q = sample_disc(rng) * l.radius;
        Frame f(l.direction);
        e.origin = l.position + q.x * f.t + q.y * f.b;
        e.dir = l.direction;
        break;
    }
    }
    return e;
}

LightIncidence sample_incidence(const Light &l, const glm::dvec3 &p, Rng &rng) {
    LightIncidence li;
    auto towards = [&](const glm::dvec3 &q) {
        glm::dvec3 v = q - p;
        li.dist = glm::length(v);
        li.wi = li.dist > 0 ? v / li.dist : glm::dvec3(0, 1, 0);
    };
    switch (l.type) {
    case LightType::Point:
    case LightType::Spot:
        towards(l.position);
        if (li.dist > 0) li.irradiance = l.intensity(-li.wi) / (li.dist * li.dist);
        break;
    case LightType::Rectangle: {
        // The second draw goes along u: the order every image so far was rendered with.
        const double u1 = rng.uniform(), u2 = rng.uniform();
        towards(l.position + (u2 - 0.5) * l.edge_u + (u1 - 0.5) * l.edge_v);
        glm::dvec3 n = glm::normalize(glm::cross(l.edge_u, l.edge_v));
        double cos_l = -glm::dot(li.wi, n);
        // Radiance P / (pi A) times the solid angle A cos / d^2 per unit pdf 1/A.
        if (cos_l > 0 && li.dist > 0) li.irradiance = l.power * cos_l / (kPi * li.dist * li.dist);
        break;
    }
    case LightType::Sphere: {
        const double u1 = rng.uniform(), u2 = rng.uniform();
        glm::dvec3 n = sample_sphere(u2, u1);
        towards(l.position + l.radius * n);
        double cos_l = -glm::dot(li.wi, n);
        // Radiance P / (pi 4 pi R^2), area 4 pi R^2: the far half of the samples adds 0.
        if (cos_l > 0 && li.dist > 0) li.irradiance = l.power * cos_l / (kPi * li.dist * li.dist);
        break;
    }
    case LightType::Directional: {
        glm::dvec3 v = p - l.position;
        double along = glm::dot(v, l.direction);
        glm::dvec3 radial = v - along * l.direction;
        li.wi = -l.direction;
        li.dist = along;
        if (along > 0 && glm::dot(radial, radial) <= l.radius * l.radius)
            li.irradiance = l.power / (kPi * l.radius * l.radius);
        break;
    }
    }
    return li;
}

LightSampler::LightSampler(const std::vector<Light> &lights) : lights_(&lights) {
    double sum = 0;
    for (const Light &l : lights) {
        sum += std::max(0.0, mean(l.power));
        total_ += l.power;
    }
    if (lights.empty() || !(sum > 0)) return;  // empty(): nothing to emit
    double acc = 0;
    for (const Light &l : lights) {
        cones_.emplace_back(l);
        double p = std::max(0.0, mean(l.power)) / sum;
        prob_.push_back(p);
        acc += p;
        cdf_.push_back(acc);
    }
    cdf_.back() = 1.0;
}

Emission LightSampler::sample(Rng &rng) const {
    double u = rng.uniform();
    size_t i = size_t(std::upper_bound(cdf_.begin(), cdf_.end(), u) - cdf_.begin());
    i = std::min(i, cdf_.size() - 1);
    while (prob_[i] == 0 && i > 0) --i;  // u landed on a zero-width step
    Emission e = sample_light((*lights_)[i], cones_[i], rng);
    e.power /= prob_[i];
    e.light = int(i);
    return e;
}

}  // namespace vp
