#include "scene/materials.h"

#include <algorithm>
#include <cmath>

namespace vp {

double fresnel_dielectric(double cos_i, double eta) {
    cos_i = std::clamp(std::fabs(cos_i), 0.0, 1.0);
    double sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if (sin2_t >= 1.0) return 1.0;
    double cos_t = std::sqrt(1.0 - sin2_t);
    // eta = n_i / n_t: divide the textbook forms by n_t.
    double rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    double rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

glm::dvec3 reflect(const glm::dvec3 &d, const glm::dvec3 &n) { return d - 2.0 * glm::dot(d, n) * n; }

bool refract(const glm::dvec3 &d, const glm::dvec3 &n, double eta, glm::dvec3 &t) {
    double cos_i = -glm::dot(d, n);
    double sin2_t = eta * eta * std::max(0.0, 1.0 - cos_i * cos_i);
    if (sin2_t >= 1.0) return false;
    double cos_t = std::sqrt(1.0 - sin2_t);
    t = glm::normalize(eta * d + (eta * cos_i - cos_t) * n);
    return true;
}

}  // namespace vp
