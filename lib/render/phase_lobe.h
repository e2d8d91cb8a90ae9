// The Henyey-Greenstein phase function averaged over a von Mises-Fisher lobe of incident
// directions (docs/method.md §2.4):
//
//   F(g, kappa, c) = ∫ hg(g, w . v) vMF(w; mu, kappa) dw,   c = mu . v,
//
// what one Gaussian of photons with that lobe scatters toward the direction of travel v (for
// an eye ray of direction d, v = -d). It depends on mu and v only through c. A table per g
// holds log F on a grid bilinear in x = ((1 - c) / 2)^(1/4), which crowds the nodes into the
// forward peak, and y = sqrt(kappa) / (1 + sqrt(kappa)), uniform in the lobe's angular width;
// y = 1 (a delta lobe) is hg itself. Entries come from the Funk-Hecke series (exact up to a
// truncation below 1e-12), which tests check against quadrature over the sphere.
#pragma once
#include <vector>

#include "util/vmf.h"

namespace vp {

// The exact value by the Funk-Hecke (Legendre) series: hg has coefficients g^l, the lobe
// I_{l+1/2}(kappa) / I_{1/2}(kappa). kappa = infinity gives hg(g, c).
double phase_lobe_series(double g, double kappa, double cos_theta);

class PhaseLobeTable {
public:
    static constexpr int kCosCells = 256;
    static constexpr int kKappaCells = 128;
    explicit PhaseLobeTable(double g);
    double g() const { return g_; }
    // The table's row coordinate of a concentration, y * kKappaCells (kept per Gaussian).
    static double row(double kappa);
    // F at the cosine between the lobe's mean direction and the direction of travel out.
    double eval_row(double cos_theta, double row) const;
    double eval(double cos_theta, double kappa) const { return eval_row(cos_theta, row(kappa)); }

private:
    double g_;
    std::vector<double> log_f_;  // (kKappaCells + 1) rows of kCosCells + 1
};

// The vMF lobe exactly (the table row of its concentration precomputed): what the lobe's vMF
// reading would render, kept to measure the HG-shaped reading against.
struct PreparedLobe {
    glm::dvec3 mu{0.0, 0.0, 1.0};
    double row = 0, alpha = 1;
};
PreparedLobe prepare_lobe(const Lobe &l);
// The phase function averaged over a lobe (vMF and uniform parts) toward direction of travel
// `out`.
double lobe_phase(const PhaseLobeTable &t, const PreparedLobe &l, const glm::dvec3 &out);

// A lobe as the renderers read it: the HG-shaped lobe of the stored lobe's two moments
// (util/vmf.h hg_lobe_from_moments). Photons that scattered in an HG medium, and a light's cone
// seen across a Gaussian, are peaked and long-tailed like HG lobes, which the vMF of the same
// moments is not (docs/method.md §2.4: on examples/forward-fog it renders the glow near the ball
// 10-20% too dim). hg averaged over it is closed form, hg convolved with hg being hg of the
// product of the gs: alpha hg(g h, c) + (1 - alpha) / (4 pi), no table.
struct PreparedHgLobe {
    glm::dvec3 mu{0.0, 0.0, 1.0};
    double h = 0, alpha = 0;
};
PreparedHgLobe prepare_hg_lobe(const Lobe &l);
double hg_lobe_phase(double g, const PreparedHgLobe &l, const glm::dvec3 &out);

// What a Gaussian in a medium of HG parameter g scatters toward direction of travel `out`:
// the phase function averaged over its two lobes weighted by its direct fraction.
inline double lobes_phase(double g, double direct, const PreparedHgLobe &direct_lobe,
                          const PreparedHgLobe &lobe, const glm::dvec3 &out) {
    const double scattered = hg_lobe_phase(g, lobe, out);
    return direct > 0 ? direct * hg_lobe_phase(g, direct_lobe, out) + (1 - direct) * scattered : scattered;
}

// One table per g, built on first use (milliseconds) and kept; thread-safe.
const PhaseLobeTable &phase_lobe_table(double g);

}  // namespace vp
