// Warping uniform random numbers to directions and points; each function documents its pdf
// so estimators can divide by it. Directions are unit glm::dvec3.
#pragma once
#include <cmath>

#include <glm/glm.hpp>

#include "util/rng.h"

namespace vp {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInv4Pi = 1.0 / (4.0 * kPi);

// Orthonormal basis (t, b, n) around unit n (Duff et al. 2017, branchless).
struct Frame {
    glm::dvec3 t, b, n;
    explicit Frame(const glm::dvec3 &nn) : n(nn) {
        double s = std::copysign(1.0, n.z);
        double a = -1.0 / (s + n.z), c = n.x * n.y * a;
        t = {1.0 + s * n.x * n.x * a, s * c, -s * n.x};
        b = {c, s + n.y * n.y * a, -n.y};
    }
    glm::dvec3 to_world(const glm::dvec3 &v) const { return v.x * t + v.y * b + v.z * n; }
};

// Uniform on the unit sphere; pdf 1/(4 pi).
inline glm::dvec3 sample_sphere(double u1, double u2) {
    double z = 1.0 - 2.0 * u1, r = std::sqrt(std::max(0.0, 1.0 - z * z)), phi = 2.0 * kPi * u2;
    return {r * std::cos(phi), r * std::sin(phi), z};
}

// Cosine-weighted on the hemisphere around +z; pdf cos(theta)/pi.
inline glm::dvec3 sample_cosine_hemisphere(double u1, double u2) {
    double r = std::sqrt(u1), phi = 2.0 * kPi * u2;
    return {r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0, 1.0 - u1))};
}

// Uniform on the unit disc (concentric map of Shirley and Chiu, low distortion).
inline glm::dvec2 sample_disc(double u1, double u2) {
    double a = 2.0 * u1 - 1.0, b = 2.0 * u2 - 1.0;
    if (a == 0 && b == 0) return {0, 0};
    double r, phi;
    if (std::fabs(a) > std::fabs(b)) {
        r = a;
        phi = (kPi / 4) * (b / a);
    } else {
        r = b;
        phi = kPi / 2 - (kPi / 4) * (a / b);
    }
    return {r * std::cos(phi), r * std::sin(phi)};
}

// The samplers above from two draws of rng, in Rng::uniform2's order.
inline glm::dvec3 sample_sphere(Rng &rng) {
    double u1, u2;
    rng.uniform2(u1, u2);
    return sample_sphere(u1, u2);
}
inline glm::dvec3 sample_cosine_hemisphere(Rng &rng) {
    double u1, u2;
    rng.uniform2(u1, u2);
    return sample_cosine_hemisphere(u1, u2);
}
inline glm::dvec2 sample_disc(Rng &rng) {
    double u1, u2;
    rng.uniform2(u1, u2);
    return sample_disc(u1, u2);
}

}  // namespace vp
