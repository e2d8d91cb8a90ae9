// The Henyey-Greenstein phase function averaged over a Gaussian's lobe of incident directions,
// as the renderers read the lobe (docs/method.md §2.4): what one Gaussian of photons with that
// lobe scatters toward the direction of travel v (for an eye ray of direction d, v = -d).
#pragma once
#include "scene/medium.h"
#include "util/vmf.h"

namespace vp {

// A lobe as the renderers read it: the HG-shaped lobe of the stored lobe's two moments
// (util/vmf.h hg_lobe_from_moments). Photons that scattered in an HG medium, and a light's cone
// seen across a Gaussian, are peaked and long-tailed like HG lobes, which the vMF of the same
// moments is not (docs/method.md §2.4: on examples/forward-fog it renders the glow near the ball
// 10-20% too dim). hg averaged over it is closed form, hg convolved with hg being hg of the
// product of the gs: alpha hg(g h, c) + (1 - alpha) / (4 pi).
struct PreparedHgLobe {
    glm::dvec3 mu{0.0, 0.0, 1.0};
    double h = 0, alpha = 0;
};
PreparedHgLobe prepare_hg_lobe(const Lobe &l);
// Inline: the LOD render evaluates it once or twice for every Gaussian it integrates.
inline double hg_lobe_phase(double g, const PreparedHgLobe &l, const glm::dvec3 &out) {
    return l.alpha * hg_phase(g * l.h, glm::dot(l.mu, out)) + (1 - l.alpha) * kIsotropicPhase;
}

// What a Gaussian in a medium of HG parameter g scatters toward direction of travel `out`:
// the phase function averaged over its two lobes weighted by its direct fraction.
inline double lobes_phase(double g, double direct, const PreparedHgLobe &direct_lobe,
                          const PreparedHgLobe &lobe, const glm::dvec3 &out) {
    const double scattered = hg_lobe_phase(g, lobe, out);
    return direct > 0 ? direct * hg_lobe_phase(g, direct_lobe, out) + (1 - direct) * scattered : scattered;
}

}  // namespace vp
