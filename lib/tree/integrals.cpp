#include "tree/integrals.h"

#include <cmath>

#include <cerf.h>

#include "util/erfcx.h"
#include "util/fast_exp.h"

namespace vp {

double erfcx(double x) { return x >= 0 ? erfcx_nonnegative(x) : ::erfcx(x); }

bool RayGaussian::prepare(const glm::dvec3 &m, const Sym3 &cov) {
    Cholesky c(cov);
    if (!c.ok) return false;
    mean = m;
    precision = c.inverse();
    norm = std::exp(-1.5 * std::log(2 * M_PI) - 0.5 * c.log_det());
    return true;
}

RayQuadratic ray_quadratic(const RayGaussian &g, const glm::dvec3 &o, const glm::dvec3 &d) {
    RayQuadratic q;
    glm::dvec3 pd = g.precision.mul(d);
    glm::dvec3 delta = g.mean - o;
    q.a = glm::dot(d, pd);
    q.tc = glm::dot(delta, pd) / q.a;
    // The offset of the closest approach, not c - b²/a: no cancellation when the ray passes
    // near a small, distant Gaussian.
    q.m2 = std::max(0.0, g.precision.quad(delta - q.tc * d));
    return q;
}

double segment_integral(const RayGaussian &g, const RayQuadratic &q, double sigma, double t0, double t1) {
    if (!(t1 > t0)) return 0.0;
    const double a = q.a;
    // exp(-sigma t) folds into the quadratic: the peak moves to ts = tc - sigma/a.
    const double ts = q.tc - sigma / a;
    const double s = std::sqrt(0.5 * a);
    const double u0 = s * (t0 - ts), u1 = s * (t1 - ts);
    const double k = g.norm * std::sqrt(M_PI / (2 * a));
    // Exponent of the integrand at t (every term <= 0 for t >= 0, so exp never overflows).
    auto log_integrand = [&](double t) {
        double dt = t - q.tc;
        return -0.5 * a * dt * dt - 0.5 * q.m2 - sigma * t;
    };
    // Every exponent below is <= 0 (t0 >= 0; the products pair factors of opposite signs) and
    // every erfc or erfcx argument >= 0: the inline forms of util/ apply (a fifth of a render
    // went to libm's exp and erfc and libcerf's erfcx).
    if (u0 >= 0) {  // peak before the segment: integrand decreasing
        double tail = std::isinf(u1) ? 0.0 : erfcx_nonnegative(u1) * exp_nonpositive((u0 - u1) * (u0 + u1));
        return k * exp_nonpositive(log_integrand(t0)) * (erfcx_nonnegative(u0) - tail);
    }
    if (u1 <= 0) {  // peak after the segment: integrand increasing
        return k * exp_nonpositive(log_integrand(t1)) *
               (erfcx_nonnegative(-u1) - erfcx_nonnegative(-u0) * exp_nonpositive((u1 - u0) * (u1 + u0)));
    }
    // Peak inside: erf(u1) - erf(u0) = 2 - erfc(u1) - erfc(-u0), both terms in [0, 1].
    // erfc(6) = 2e-17 is below half an ulp of 2: far tails cost no special function.
    double log_peak = -0.5 * q.m2 - sigma * ts - sigma * sigma / (2 * a);
    double tail1 = u1 > 6 ? 0.0 : erfc_nonnegative(u1), tail0 = u0 < -6 ? 0.0 : erfc_nonnegative(-u0);
    return k * exp_nonpositive(log_peak) * (2.0 - tail1 - tail0);
}

glm::dvec3 segment_integral_rgb(const RayGaussian &g, const RayQuadratic &q, const glm::dvec3 &sigma_t,
                                double t0, double t1) {
    glm::dvec3 r;
    r.x = segment_integral(g, q, sigma_t.x, t0, t1);
    r.y = sigma_t.y == sigma_t.x ? r.x : segment_integral(g, q, sigma_t.y, t0, t1);
    r.z = sigma_t.z == sigma_t.x   ? r.x
          : sigma_t.z == sigma_t.y ? r.y
                                   : segment_integral(g, q, sigma_t.z, t0, t1);
    return r;
}

double line_integral_peak_bound(const Sym3 &cov) {
    Eigen3 e(cov);
    return 1.0 / (2 * M_PI * std::sqrt(std::max(e.values[0], 0.0) * std::max(e.values[1], 0.0)));
}

}  // namespace vp
