// Homogeneous and grid (heterogeneous, scene/grid_medium.h) participating media with an isotropic or Henyey-Greenstein phase function, and the medium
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
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "scene/grid_medium.h"
#include "util/linalg.h"
#include "util/rng.h"
#include "util/sampling.h"

namespace vp {

constexpr int kVacuum = -1;

// The isotropic phase function, 1/(4 pi) per steradian.
constexpr double kIsotropicPhase = 0.07957747154594767;

// The Henyey-Greenstein phase function per steradian, with cos_theta the cosine between the
// directions of travel before and after scattering (g > 0 scatters forward).
inline double hg_phase(double g, double cos_theta) {
    const double den = 1 + g * g - 2 * g * cos_theta;
    return kIsotropicPhase * (1 - g * g) / (den * std::sqrt(den));
}

// The cosine of an HG-distributed scattering angle from a uniform u by inverting its CDF. The
// textbook form (1 + g^2 - s^2) / (2g), s = (1 - g^2) / (1 + g - 2gu), cancels catastrophically
// for small |g|; expanded over the common denominator it needs no division by g, so every g
// in (-1, 1), 0 included, samples the exact density.
inline double sample_hg_cos(double g, double u) {
    const double v = 1 - 2 * u, a = 1 + g * v;
    const double num = v * (1 + g * g) + 0.5 * g * (v * v + 3) + 0.5 * g * g * g * (v * v - 1);
    return std::clamp(num / (a * a), -1.0, 1.0);
}

struct Medium {
    std::string name;
    Rgb sigma_s{0.0};  // scattering coefficient per unit length (scene units)
    Rgb sigma_a{0.0};  // absorption coefficient per unit length
    double g = 0;      // HG asymmetry in (-1, 1); 0 is the isotropic phase function
    // A grid medium (scene type "grid"): sigma_s and sigma_a are scaled by this density; the
    // per-distance members below (transmittance(dist)) then do not apply. Null: homogeneous.
    std::shared_ptr<const DensityGrid> grid;

    bool isotropic() const { return g == 0; }
    // The phase function for unit directions of travel d_in (arriving) and d_out (leaving).
    double phase(const glm::dvec3 &d_in, const glm::dvec3 &d_out) const {
        return isotropic() ? kIsotropicPhase : hg_phase(g, glm::dot(d_in, d_out));
    }
    // A direction of travel after scattering, drawn from the phase function (pdf = phase()).
    // Isotropic media draw exactly what they drew before HG existed (same numbers, same order).
    glm::dvec3 sample_phase(const glm::dvec3 &d_in, Rng &rng) const {
        if (isotropic()) return sample_sphere(rng);
        double u1, u2;
        rng.uniform2(u1, u2);
        const double c = sample_hg_cos(g, u1), s = std::sqrt(std::max(0.0, 1 - c * c));
        const double phi = 2 * kPi * u2;
        return glm::normalize(Frame(d_in).to_world({s * std::cos(phi), s * std::sin(phi), c}));
    }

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
    // Transmittance from o along unit d over dist, for either kind of medium (a grid's by its
    // piecewise-constant density, grid_medium.h).
    // A grid's optical depth is sigma_t times the density integrated along the ray, so it is
    // the homogeneous transmittance of that density-weighted length.
    Rgb transmittance(const glm::dvec3 &o, const glm::dvec3 &d, double dist) const {
        return transmittance(grid ? grid->piecewise_depth(o, d, dist) : dist);
    }
    // The throughput factors of a real collision in delta_track (below): scattered and absorbed.
    Rgb grid_collision_weight() const { return grey() ? sigma_s / sigma_t() : sigma_s / mean_sigma_t(); }
    Rgb grid_absorption_weight() const { return grey() ? sigma_a / sigma_t() : sigma_a / mean_sigma_t(); }
    double mean_sigma_t() const {
        const Rgb t = sigma_t();
        return (t.x + t.y + t.z) / 3;
    }
    bool grey() const {
        return sigma_s.x == sigma_s.y && sigma_s.y == sigma_s.z && sigma_a.x == sigma_a.y &&
               sigma_a.y == sigma_a.z;
    }
    bool empty() const {
        if (grid && grid->empty()) return true;
        Rgb t = sigma_t();
        return t.x == 0 && t.y == 0 && t.z == 0;
    }
};

// Delta tracking (Woodcock) through a grid medium against its block majorants, the max-channel
// extinction kmax times the block's max density: the distance of the first real collision on
// o + t d (unit d) in [0, tmax), or infinity. Grey media: a tentative collision is real with
// probability density / block max, the classic algorithm (no weights; a real collision then
// has the weight sigma_s / sigma_t, grid_collision_weight()). Chromatic media (weighted delta
// tracking): real with probability density kmean / majorant (kmean the channels' mean
// extinction), the same for every channel, so a real collision weighs sigma_s / kmean and a
// null one multiplies beta per channel by (majorant - density sigma_t) / (majorant - density
// kmean): every channel's transmittance and collision density stay unbiased. Free flight in a
// grey grid of constant density draws the numbers a homogeneous medium draws.
double delta_track(const Medium &m, const glm::dvec3 &o, const glm::dvec3 &d, double tmax, Rgb &beta,
                   Rng &rng);

// delta_track with the distance to the surface, tmax, asked of surface() (called at most
// once) only when the tracking needs it: before the first majorant block that touched
// flags (DensityGrid::mark_blocks; null: every block) or that begins after o (o outside the
// grid). So a collision reached through untouched blocks from o costs no ray query. Every
// number drawn and every value computed is delta_track's with that tmax: the walk is the
// same, the blocks past tmax are not tracked and the one across it is clipped.
template <class Surface>
double delta_track_lazy(const Medium &m, const glm::dvec3 &o, const glm::dvec3 &d,
                        const std::vector<uint8_t> *touched, Surface &&surface, Rgb &beta, Rng &rng) {
    const DensityGrid &g = *m.grid;
    const Rgb k = m.sigma_t();
    const double kmax = max_channel(k);
    const bool grey = m.grey();
    const double kmean = (k.x + k.y + k.z) / 3;
    double tau = -std::log(rng.uniform_open0());  // optical depth to the next tentative collision
    double hit = HUGE_VAL, tmax = HUGE_VAL;
    bool asked = false, first = true;
    g.blocks(o, d, 0.0, HUGE_VAL, [&](const DensityGrid::Block &b) {
        if (!asked && ((first && b.t0 > 0) || !touched || (*touched)[b.index])) {
            tmax = surface();
            asked = true;
        }
        first = false;
        if (!(b.t0 < tmax)) return false;
        const double t1 = std::min(b.t1, tmax);
        const double sb = double(b.hi) * kmax;
        if (!(sb > 0)) return true;
        double t = b.t0;
        for (;;) {
            const double room = sb * (t1 - t);
            if (tau >= room) {
                tau -= room;  // memoryless: the rest carries into the next block
                return true;
            }
            t += tau / sb;
            const double rho = g.density(o + t * d);
            if (grey) {
                // At the block's max a collision is real for sure: no draw.
                if (rho >= double(b.hi) || rng.uniform() * double(b.hi) < rho) {
                    hit = t;
                    return false;
                }
            } else {
                // Real with probability rho kmean / majorant, which keeps the null weights
                // bounded by kmax / (kmax - kmean) (with kmax instead they diverge where the
                // density nears the block's max: heavy tails that bias any finite run).
                if (rng.uniform() * sb < rho * kmean) {
                    hit = t;
                    return false;
                }
                for (int c = 0; c < 3; ++c) beta[c] *= (sb - rho * k[c]) / (sb - rho * kmean);
            }
            tau = -std::log(rng.uniform_open0());
        }
    });
    return hit;
}

}  // namespace vp
