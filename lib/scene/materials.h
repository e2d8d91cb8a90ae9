// Surface materials and the specular helpers the photon tracer and the renderers share.
//
// Direction conventions: `d` is a direction of travel (pointing into the surface for an
// incident ray); `n` is a unit normal on the side the ray arrives from, dot(d, n) < 0.
// eta = n_incident / n_transmitted.
#pragma once
#include <string>

#include <glm/glm.hpp>

#include "util/linalg.h"

namespace vp {

enum class MaterialType {
    Diffuse,     // Lambertian reflector with RGB albedo
    Mirror,      // perfect specular reflector with RGB tint
    Dielectric,  // smooth glass/water: Fresnel reflection and refraction, RGB tint on both
    Absorber,    // black: ends every path
    Interface,   // invisible boundary between two media (no reflection, no refraction)
    Emitter,     // the surface of an area light (scene v2): seen, it shows the light's
                 // radiance; every path that reaches it ends there (black, as in Mitsuba, pbrt)
};

struct Material {
    std::string name;
    MaterialType type = MaterialType::Diffuse;
    Rgb albedo{0.8};            // Diffuse: reflectance
    Rgb tint{1.0};              // Mirror, Dielectric: multiplies specularly reflected/refracted power
    double ior = 1.5;           // Dielectric: index of refraction on the inside...
    double exterior_ior = 1.0;  // ...and on the outside

    bool specular() const { return type == MaterialType::Mirror || type == MaterialType::Dielectric; }
};

// Unpolarised Fresnel reflectance of a smooth dielectric boundary. cos_i = |cos| of the
// incidence angle, eta = n_i / n_t. Returns 1 under total internal reflection.
double fresnel_dielectric(double cos_i, double eta);

// Mirror reflection of the direction of travel d about the unit normal n (either side).
glm::dvec3 reflect(const glm::dvec3 &d, const glm::dvec3 &n);

// Snell refraction of d through a surface with unit normal n on the incident side
// (dot(d, n) < 0), eta = n_i / n_t. False under total internal reflection.
bool refract(const glm::dvec3 &d, const glm::dvec3 &n, double eta, glm::dvec3 &t);

}  // namespace vp
