// Von Mises-Fisher lobes on the unit sphere (docs/method.md §2.3): the distribution of the
// incident directions of a Gaussian's photons, density kappa / (4 pi sinh kappa) *
// exp(kappa mu . w). Its mean resultant vector E[w] = A(kappa) mu is what sums and merges
// linearly, so fits and merges keep the resultant and turn it back into (mu, kappa).
#pragma once
#include <cmath>

#include <glm/glm.hpp>

namespace vp {

struct Lobe {
    glm::dvec3 mu{0.0, 0.0, 1.0};  // mean direction of travel (unit)
    double kappa = 0;              // concentration; 0 is the uniform (isotropic) lobe
    bool operator==(const Lobe &o) const { return mu == o.mu && kappa == o.kappa; }
};

// Mean resultant length A(kappa) = coth kappa - 1/kappa of a vMF lobe on the 2-sphere.
inline double vmf_mean_resultant(double kappa) {
    if (!(kappa > 0)) return 0;
    // The series avoids the cancellation of coth - 1/kappa near 0.
    if (kappa < 1e-3) return kappa / 3 - kappa * kappa * kappa / 45;
    if (kappa > 40) return 1 - 1 / kappa;  // coth kappa = 1 to double precision
    return 1 / std::tanh(kappa) - 1 / kappa;
}

// Largest concentration a fit or a merge produces: a lobe this narrow (about 0.06 degrees)
// is a delta to every phase function the renderer tabulates, and it keeps float32 exact.
constexpr double kMaxLobeKappa = 1e6;

// The concentration whose mean resultant length is r in [0, 1): Banerjee et al.'s estimate
// r (3 - r^2) / (1 - r^2) refined by Newton steps on A(kappa) = r, so that a lobe turned back
// into its resultant gives the same r (merges stay exact moment matches).
inline double vmf_kappa(double r) {
    if (!(r > 0)) return 0;
    if (!(r < 1 - 1 / kMaxLobeKappa)) return kMaxLobeKappa;
    double k = r * (3 - r * r) / (1 - r * r);
    for (int i = 0; i < 3; ++i) {
        const double a = vmf_mean_resultant(k);
        const double da = 1 - a * a - 2 * a / k;  // A'(kappa)
        if (!(da > 0)) break;
        const double next = k - (a - r) / da;
        if (!(next > 0)) break;
        k = next;
    }
    return std::min(k, kMaxLobeKappa);
}

// The lobe of a weighted set of unit directions from their sums: sum_w = sum of weights,
// sum_d = sum of weight * direction.
inline Lobe lobe_from_sums(double sum_w, const glm::dvec3 &sum_d) {
    Lobe l;
    const double len = glm::length(sum_d);
    if (!(sum_w > 0) || !(len > 0)) return l;
    l.mu = sum_d / len;
    l.kappa = vmf_kappa(std::min(len / sum_w, 1.0));
    return l;
}

// The mean resultant vector A(kappa) mu of a lobe (what lobe_from_sums inverts).
inline glm::dvec3 lobe_resultant(const Lobe &l) { return l.mu * vmf_mean_resultant(l.kappa); }

}  // namespace vp
