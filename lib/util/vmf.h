// Direction lobes on the unit sphere (docs/method.md §2.4): the distribution of the incident
// directions of a Gaussian's photons as a von Mises-Fisher lobe of weight alpha plus a uniform
// part of weight 1 - alpha,
//
//   p(w) = alpha kappa / (4 pi sinh kappa) exp(kappa mu . w) + (1 - alpha) / (4 pi).
//
// One vMF alone cannot hold a beam's photons (a delta of unscattered arrivals on a broad
// multiply-scattered base): fitted to the mean direction only it is too wide at the peak and
// too thin in the tails. The uniform part lets the lobe match the first two moments, E[w] and
// E[w wᵀ] projected on mu, which is what fits and merges carry (they add linearly).
#pragma once
#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

#include "util/linalg.h"

namespace vp {

struct Lobe {
    glm::dvec3 mu{0.0, 0.0, 1.0};  // mean direction of travel (unit)
    double kappa = 0;              // concentration of the vMF part; 0: uniform (isotropic)
    double alpha = 1;              // weight of the vMF part in [0, 1]
    bool operator==(const Lobe &o) const { return mu == o.mu && kappa == o.kappa && alpha == o.alpha; }
};

// Mean resultant length A(kappa) = coth kappa - 1/kappa = E[mu . w] of a vMF lobe.
inline double vmf_mean_resultant(double kappa) {
    if (!(kappa > 0)) return 0;
    // The series avoids the cancellation of coth - 1/kappa near 0.
    if (kappa < 1e-3) return kappa / 3 - kappa * kappa * kappa / 45;
    if (kappa > 40) return 1 - 1 / kappa;  // coth kappa = 1 to double precision
    return 1 / std::tanh(kappa) - 1 / kappa;
}

// E[P2(mu . w)] = 1 - 3 A(kappa) / kappa of a vMF lobe (P2 the Legendre polynomial).
inline double vmf_p2(double kappa) {
    if (!(kappa > 0)) return 0;
    if (kappa < 1e-2) return kappa * kappa / 15 - 2 * kappa * kappa * kappa * kappa / 315;
    return 1 - 3 * vmf_mean_resultant(kappa) / kappa;
}

// Largest concentration a fit or a merge produces: a lobe this narrow (about 0.06 degrees)
// is a delta to every phase function the renderer tabulates, and it keeps float32 exact.
constexpr double kMaxLobeKappa = 1e6;

// A'(kappa), the slope of the mean resultant length, without the cancellation of
// 1 - A^2 - 2A/kappa at either end.
inline double vmf_mean_resultant_slope(double kappa) {
    if (kappa < 1e-3) return 1.0 / 3 - kappa * kappa / 15;
    if (kappa > 40) return 1 / (kappa * kappa);
    const double a = vmf_mean_resultant(kappa);
    return 1 - a * a - 2 * a / kappa;
}

// The concentration whose mean resultant length is r in [0, 1): Banerjee et al.'s estimate
// r (3 - r^2) / (1 - r^2) refined by Newton steps on A(kappa) = r.
inline double vmf_kappa(double r) {
    if (!(r > 0)) return 0;
    if (!(r < 1 - 1 / kMaxLobeKappa)) return kMaxLobeKappa;
    double k = r * (3 - r * r) / (1 - r * r);
    for (int i = 0; i < 3; ++i) {
        const double a = vmf_mean_resultant(k), da = vmf_mean_resultant_slope(k);
        if (!(da > 0)) break;
        const double next = k - (a - r) / da;
        if (!(next > 0)) break;
        k = next;
    }
    return std::min(k, kMaxLobeKappa);
}

// The concentration in [e^lo, e^hi] whose P2(kappa) / A(kappa) is rho (that ratio rises from
// 0 to 1 with kappa): Newton steps in log kappa inside a bracket that each step narrows (a
// bisection where a step would leave it), to about 1e-12 in four or five steps; 60
// bisections, which it replaced, took 3 us a lobe in the fit's serial M-step. *steps (if
// given): the steps taken.
inline double vmf_kappa_of_p2_ratio(double rho, double lo, double hi, int *steps = nullptr) {
    // Start from the ends' asymptotes, P2 / A = kappa / 5 near 0 and 1 - 2 / kappa at large kappa.
    double x = std::clamp(std::log(rho * (5 - 3 * rho) / (1 - rho)), lo, hi);
    int n = 0;
    while (n < 100 && hi - lo > 1e-14 * std::max(1.0, std::fabs(x))) {
        ++n;
        const double k = std::exp(x), a = vmf_mean_resultant(k), p = vmf_p2(k), f = p / a - rho;
        if (f == 0) break;
        (f < 0 ? lo : hi) = x;
        // d(P2 / A) / d log kappa, with P2' = 3 (A - kappa A') / kappa^2.
        const double da = vmf_mean_resultant_slope(k);
        const double slope = k * (3 * (a - k * da) / (k * k) * a - p * da) / (a * a);
        double next = x - f / slope;
        if (!(next >= lo && next <= hi)) next = 0.5 * (lo + hi);
        const double step = next - x;
        x = next;
        if (std::fabs(step) < 1e-12 * std::max(1.0, std::fabs(x))) break;
    }
    if (steps) *steps = n;
    return std::exp(x);
}

// The lobe with first moment m1 = E[mu . w] and second m2 = E[P2(mu . w)] along mu: kappa from
// m2 / m1 = P2(kappa) / A(kappa), then alpha = m1 / A(kappa). Where that would exceed 1
// (directions more spread than any vMF of that mean) the lobe is the plain vMF of the first
// moment.
inline Lobe lobe_from_moments(const glm::dvec3 &mu, double m1, double m2) {
    Lobe l;
    if (!(m1 > 0)) return l;
    l.mu = mu;
    m1 = std::min(m1, 1.0);
    const double k1 = vmf_kappa(m1), rho = m2 / m1;
    if (!(rho > vmf_p2(k1) / m1)) {
        l.kappa = k1;
        return l;
    }
    l.kappa = rho >= vmf_p2(kMaxLobeKappa) / vmf_mean_resultant(kMaxLobeKappa)
                  ? kMaxLobeKappa
                  : vmf_kappa_of_p2_ratio(rho, std::log(k1), std::log(kMaxLobeKappa));
    l.alpha = std::min(1.0, m1 / vmf_mean_resultant(l.kappa));
    return l;
}

// The lobe of a weighted set of unit directions from their sums: sum_w = Σ weights, sum_d =
// Σ w d, sum_dd = Σ w d dᵀ.
inline Lobe lobe_from_sums(double sum_w, const glm::dvec3 &sum_d, const Sym3 &sum_dd) {
    const double len = glm::length(sum_d);
    if (!(sum_w > 0) || !(len > 0)) return Lobe();
    const glm::dvec3 mu = sum_d / len;
    return lobe_from_moments(mu, len / sum_w, 0.5 * (3 * sum_dd.quad(mu) / sum_w - 1));
}

// E[w] and E[w wᵀ] of a lobe (what lobe_from_sums inverts, with sum_w = 1).
inline glm::dvec3 lobe_resultant(const Lobe &l) { return l.mu * (l.alpha * vmf_mean_resultant(l.kappa)); }
inline Sym3 lobe_second_moment(const Lobe &l) {
    // A vMF's is (A / kappa) I + P2 mu muᵀ, i.e. (1 - P2) / 3 across and (1 + 2 P2) / 3 along.
    const double p2 = l.alpha * vmf_p2(l.kappa);
    return Sym3::identity((1 - p2) / 3) + Sym3::outer(l.mu) * p2;
}

// The first two moments along mu, m1 = E[mu . w] and m2 = E[P2(mu . w)], of a lobe.
inline double lobe_m1(const Lobe &l) { return l.alpha * vmf_mean_resultant(l.kappa); }
inline double lobe_m2(const Lobe &l) { return l.alpha * vmf_p2(l.kappa); }

// The Henyey-Greenstein-shaped lobe of the same two moments, p(w) = alpha hg(h, mu . w) +
// (1 - alpha) / (4 pi): its Legendre moments are alpha h^l, so h = m2 / m1 and alpha = m1 / h.
// The directions of photons that scattered in an HG medium are mixtures of HG lobes (hg
// convolved with hg is hg of the product of the gs), with the sharp peak and long tail a vMF of
// the same moments lacks (docs/method.md §2.4). Where m2 < m1² (less peaked than any HG lobe of
// that mean) it is the plain HG lobe of the mean, h = m1.
struct HgLobe {
    double h = 0, alpha = 0;
};
inline HgLobe hg_lobe_from_moments(double m1, double m2) {
    HgLobe l;
    if (!(m1 > 0)) return l;
    m1 = std::min(m1, 1.0);
    if (m2 > m1 * m1) {
        l.h = std::min(m2 / m1, 1.0);
        l.alpha = std::min(1.0, m1 / l.h);
    } else {
        l.h = m1;
        l.alpha = 1;
    }
    return l;
}

// The direct and scattered lobes of one Gaussian from the sums over all its photons (W, D,
// DD) and over its direct ones (W0, D0, DD0); direct = W0 / W.
inline void lobes_from_sums(double W, const glm::dvec3 &D, const Sym3 &DD, double W0, const glm::dvec3 &D0,
                            const Sym3 &DD0, Lobe &lobe, Lobe &direct_lobe, double &direct) {
    direct = W > 0 ? std::clamp(W0 / W, 0.0, 1.0) : 0.0;
    direct_lobe = lobe_from_sums(W0, D0, DD0);
    lobe = lobe_from_sums(W - W0, D - D0, DD - DD0);
}

}  // namespace vp
