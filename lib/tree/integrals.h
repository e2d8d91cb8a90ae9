// Closed-form ray integrals of a 3D Gaussian times exponential attenuation (docs/method.md
// §10): the per-Gaussian building block of gmm-render.
//
//   I(t0, t1; sigma) = ∫_{t0}^{t1} exp(-sigma t) N(o + t d; mu, Sigma) dt,   |d| = 1
//
// evaluated in the erfcx form, which neither cancels nor overflows when the peak of the
// integrand lies far before or after the segment. One Gaussian is prepared once (precision
// matrix, normalisation); each ray then costs two 3x3 products and a few special functions.
#pragma once
#include "io/gmm_file.h"
#include "util/linalg.h"

namespace vp {

// A Gaussian prepared for ray integrals.
struct RayGaussian {
    glm::dvec3 mean{0.0};
    Sym3 precision;   // Sigma^-1
    double norm = 0;  // (2 pi)^-3/2 |Sigma|^-1/2
    // From a covariance; false if it is not positive definite.
    bool prepare(const glm::dvec3 &mean, const Sym3 &cov);
};

// The quadratic form of one Gaussian along one ray: the exponent is
// -(a/2)(t - tc)^2 - m2/2, with m2 >= 0 the ray's minimum squared Mahalanobis distance.
struct RayQuadratic {
    double a = 1;   // dᵀ P d > 0
    double tc = 0;  // ray parameter of the closest approach (in the Mahalanobis metric)
    double m2 = 0;  // squared Mahalanobis distance of the line from the mean
};
RayQuadratic ray_quadratic(const RayGaussian &g, const glm::dvec3 &o, const glm::dvec3 &d);

// ∫_{t0}^{t1} exp(-sigma t) N(o + t d) dt for one attenuation coefficient sigma >= 0.
// Requires 0 <= t0 <= t1; t1 may be +infinity.
double segment_integral(const RayGaussian &g, const RayQuadratic &q, double sigma, double t0, double t1);
// Per RGB channel of sigma_t (channels with equal sigma share the work).
glm::dvec3 segment_integral_rgb(const RayGaussian &g, const RayQuadratic &q, const glm::dvec3 &sigma_t,
                                double t0, double t1);

// Upper bound on the integral of N along any line whose minimum squared Mahalanobis
// distance is m2 (docs/method.md §10.4): exp(-m2/2) / (2 pi sqrt(lambda2 lambda3)), lambda2 <= lambda3 the
// two smallest eigenvalues of Sigma. Returns the factor 1/(2 pi sqrt(lambda2 lambda3)).
double line_integral_peak_bound(const Sym3 &cov);

// erfcx(x) = exp(x^2) erfc(x): util/erfcx.h for x >= 0, libcerf below.
double erfcx(double x);

}  // namespace vp
