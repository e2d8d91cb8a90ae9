// For the phase-lobe and LOD tests: the exact value of the Henyey-Greenstein phase function
// averaged over a von Mises-Fisher lobe of incident directions (docs/method.md §2.4),
//
//   F(g, kappa, c) = ∫ hg(g, w . v) vMF(w; mu, kappa) dw,   c = mu . v,
//
// the stored lobe's literal (vMF) reading, which the renderers do not use: they read every lobe
// as the HG lobe of its moments (render/phase_lobe.h). The tests keep it as the reference that
// shows what the vMF reading would get wrong. Test code only: nothing in lib/ calls it.
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

#include "util/vmf.h"
#include "scene/medium.h"

namespace vp::test {

// Terms up to l = L: the rest of the series is below (2l + 1) |g|^l < 1e-13 (capped, which
// only matters for |g| > 0.998).
inline int phase_lobe_series_terms(double g) {
    const double a = std::fabs(g);
    int L = 8;
    while (L < 20000 && (2 * L + 1) * std::pow(a, L) > 1e-13) L += 8;
    return L;
}

// a_l = I_{l+1/2}(kappa) / I_{1/2}(kappa), l = 0..L, the lobe's Legendre coefficients, from the
// ratios r_l = a_l / a_{l-1} = 1 / ((2l + 1) / kappa + r_{l+1}), by that recurrence downward from
// r = 0 at l = N (Miller). Downward an error in r_{l+1} shrinks by r_l^2 a step, which for
// l << kappa is about 1 - 2l / kappa: N must reach sqrt(L^2 + 40 kappa) to damp the start below
// round-off. (Upward, r_{l+1} = 1 / r_l - (2l + 1) / kappa from r_1 = A(kappa), the same errors
// grow by exp(L^2 / kappa): F off by up to 1e6 times behind for g = 0.8 near kappa = 175.)
inline std::vector<double> vmf_legendre_coefficients(double kappa, int L) {
    std::vector<double> a(size_t(L) + 1, 0.0);
    a[0] = 1;
    if (!(kappa > 0)) return a;
    if (std::isinf(kappa)) {
        std::fill(a.begin(), a.end(), 1.0);
        return a;
    }
    const int N = 2 * L + 60 + int(std::sqrt(40 * kappa));
    std::vector<double> r(size_t(N) + 2, 0.0);
    for (int l = N; l >= 1; --l) r[size_t(l)] = 1 / ((2 * l + 1) / kappa + r[size_t(l) + 1]);
    for (int l = 1; l <= L; ++l) a[size_t(l)] = a[size_t(l) - 1] * r[size_t(l)];
    return a;
}

// The Funk-Hecke (Legendre) series Σ_l (2l + 1) / (4 pi) g^l a_l P_l(c): hg has coefficients
// g^l, the lobe a_l; the Legendre polynomials by their recurrence. kappa = infinity (a delta
// lobe) is hg itself, which the series only approaches.
inline double phase_lobe_series(double g, double kappa, double cos_theta) {
    if (std::isinf(kappa)) return hg_phase(g, cos_theta);
    const std::vector<double> a = vmf_legendre_coefficients(kappa, phase_lobe_series_terms(g));
    const double c = std::clamp(cos_theta, -1.0, 1.0);
    double p0 = 1, p1 = c, gl = g, sum = a[0];
    if (a.size() > 1) sum += 3 * gl * a[1] * p1;
    for (size_t l = 2; l < a.size(); ++l) {
        const double p2 = ((2 * double(l) - 1) * c * p1 - (double(l) - 1) * p0) / double(l);
        gl *= g;
        sum += (2 * double(l) + 1) * gl * a[l] * p2;
        p0 = p1;
        p1 = p2;
    }
    return kIsotropicPhase * sum;
}

// What a stored lobe (vMF part and uniform rest) would scatter toward direction of travel at
// cosine c to its mean, read literally as a vMF.
inline double vmf_lobe_phase(double g, const Lobe &l, double cos_theta) {
    return l.alpha * phase_lobe_series(g, l.kappa, cos_theta) + (1 - l.alpha) * kIsotropicPhase;
}

}  // namespace vp::test
