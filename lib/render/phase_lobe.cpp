#include "render/phase_lobe.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <mutex>

#include "util/vmf.h"
#include "scene/medium.h"

namespace vp {

namespace {
// Terms up to l = L: the rest of the series is below (2l + 1) |g|^l < 1e-13 (capped, which
// only matters for |g| > 0.998, where the table's grid is too coarse anyway).
int series_terms(double g) {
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
// grow by exp(L^2 / kappa): that recurrence made the g = 0.8 table's rows near kappa = 175 and
// 225 garbage, F off by up to 1e6 times behind, the rings of a vMF-read render.)
std::vector<double> lobe_coefficients(double kappa, int L) {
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

// Σ_l (2l + 1) / (4 pi) g^l a_l P_l(c), the Legendre polynomials by their recurrence.
double series_sum(double g, const std::vector<double> &a, double c) {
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

double row_kappa(int j) {
    const double y = double(j) / PhaseLobeTable::kKappaCells;
    if (j == PhaseLobeTable::kKappaCells) return std::numeric_limits<double>::infinity();
    const double s = y / (1 - y);
    return s * s;
}
}  // namespace

double phase_lobe_series(double g, double kappa, double cos_theta) {
    if (std::isinf(kappa)) return hg_phase(g, cos_theta);
    const int L = series_terms(g);
    return series_sum(g, lobe_coefficients(kappa, L), std::clamp(cos_theta, -1.0, 1.0));
}

PhaseLobeTable::PhaseLobeTable(double g) : g_(g) {
    const int L = series_terms(g);
    const size_t stride = kCosCells + 1;
    log_f_.assign(size_t(kKappaCells + 1) * stride, 0.0);
    for (int j = 0; j <= kKappaCells; ++j) {
        const double kappa = row_kappa(j);
        const std::vector<double> a = lobe_coefficients(kappa, L);
        for (int i = 0; i <= kCosCells; ++i) {
            const double x = double(i) / kCosCells, c = 1 - 2 * x * x * x * x;
            // The delta row is the phase function itself, which the series only approaches.
            const double f = std::isinf(kappa) ? hg_phase(g, c) : series_sum(g, a, c);
            // F is an average of hg, so at least its minimum: the clamp only meets round-off.
            log_f_[size_t(j) * stride + size_t(i)] = std::log(std::max(f, hg_phase(g, g >= 0 ? -1.0 : 1.0)));
        }
    }
}

double PhaseLobeTable::row(double kappa) {
    if (!(kappa > 0)) return 0;
    const double s = std::sqrt(kappa);
    return std::isinf(s) ? double(kKappaCells) : s / (1 + s) * kKappaCells;
}

double PhaseLobeTable::eval_row(double cos_theta, double row) const {
    const double x = std::sqrt(std::sqrt(std::max(0.0, 0.5 * (1 - cos_theta))));
    const double u = std::min(x, 1.0) * kCosCells;
    const int i = std::min(int(u), kCosCells - 1), j = std::min(int(row), kKappaCells - 1);
    const double fu = u - i, fv = row - j;
    const double *r0 = &log_f_[size_t(j) * (kCosCells + 1) + size_t(i)], *r1 = r0 + (kCosCells + 1);
    const double l0 = r0[0] + (r0[1] - r0[0]) * fu, l1 = r1[0] + (r1[1] - r1[0]) * fu;
    return std::exp(l0 + (l1 - l0) * fv);
}

PreparedLobe prepare_lobe(const Lobe &l) { return {l.mu, PhaseLobeTable::row(l.kappa), l.alpha}; }

double lobe_phase(const PhaseLobeTable &t, const PreparedLobe &l, const glm::dvec3 &out) {
    return l.alpha * t.eval_row(glm::dot(l.mu, out), l.row) + (1 - l.alpha) * kIsotropicPhase;
}

PreparedHgLobe prepare_hg_lobe(const Lobe &l) {
    const HgLobe h = hg_lobe_from_moments(lobe_m1(l), lobe_m2(l));
    return {l.mu, h.h, h.alpha};
}

double hg_lobe_phase(double g, const PreparedHgLobe &l, const glm::dvec3 &out) {
    return l.alpha * hg_phase(g * l.h, glm::dot(l.mu, out)) + (1 - l.alpha) * kIsotropicPhase;
}

const PhaseLobeTable &phase_lobe_table(double g) {
    // Most renders use one g: the last table of each thread is found without the lock.
    thread_local const PhaseLobeTable *last = nullptr;
    if (last && last->g() == g) return *last;
    static std::mutex mu;
    static std::map<double, std::unique_ptr<PhaseLobeTable>> tables;
    std::lock_guard<std::mutex> lock(mu);
    auto &t = tables[g];
    if (!t) t = std::make_unique<PhaseLobeTable>(g);
    last = t.get();
    return *t;
}

}  // namespace vp
