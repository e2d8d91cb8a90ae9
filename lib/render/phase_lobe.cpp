#include "render/phase_lobe.h"

#include "util/vmf.h"
#include "scene/medium.h"

namespace vp {

PreparedHgLobe prepare_hg_lobe(const Lobe &l) {
    const HgLobe h = hg_lobe_from_moments(lobe_m1(l), lobe_m2(l));
    return {l.mu, h.h, h.alpha};
}

double hg_lobe_phase(double g, const PreparedHgLobe &l, const glm::dvec3 &out) {
    return l.alpha * hg_phase(g * l.h, glm::dot(l.mu, out)) + (1 - l.alpha) * kIsotropicPhase;
}

}  // namespace vp
