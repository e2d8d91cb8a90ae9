// Homogeneous participating media with an isotropic phase function, and the medium
// interface convention shared by every tool (as in pbrt and Mitsuba):
//  * a medium is referred to by its index in Scene::media; kVacuum (-1) is empty space;
//  * a closed shape (or a heightfield: "inside" is below it) may bound an interior medium;
//    its exterior medium is given explicitly or defaults to the scene's default medium;
//  * a ray keeps its current medium when it reflects, and takes the medium on the far side
//    of a shape when it is transmitted through a shape that is a medium transition;
//    transmission through a shape with no interior medium keeps the current medium;
//  * the scene's default medium fills all space, or only a box region; the region is
//    represented as an invisible shape (material Interface) whose interior is the default
//    medium and whose exterior is vacuum.
#pragma once
#include <cmath>
#include <string>

#include <glm/glm.hpp>

#include "util/linalg.h"

namespace vp {

constexpr int kVacuum = -1;

struct Medium {
    std::string name;
    Rgb sigma_s{0.0};  // scattering coefficient per unit length (scene units)
    Rgb sigma_a{0.0};  // absorption coefficient per unit length

    Rgb sigma_t() const { return sigma_s + sigma_a; }
    // Single-scattering albedo sigma_s / sigma_t per channel (0 where sigma_t = 0).
    Rgb albedo() const {
        Rgb t = sigma_t();
        return {t.x > 0 ? sigma_s.x / t.x : 0, t.y > 0 ? sigma_s.y / t.y : 0, t.z > 0 ? sigma_s.z / t.z : 0};
    }
    Rgb transmittance(double dist) const {
        Rgb t = sigma_t();
        return {std::exp(-t.x * dist), std::exp(-t.y * dist), std::exp(-t.z * dist)};
    }
    bool grey() const {
        return sigma_s.x == sigma_s.y && sigma_s.y == sigma_s.z && sigma_a.x == sigma_a.y &&
               sigma_a.y == sigma_a.z;
    }
    bool empty() const {
        Rgb t = sigma_t();
        return t.x == 0 && t.y == 0 && t.z == 0;
    }
};

// The isotropic phase function, 1/(4 pi) per steradian.
constexpr double kIsotropicPhase = 0.07957747154594767;

}  // namespace vp
