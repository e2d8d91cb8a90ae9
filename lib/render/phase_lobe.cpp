#include "render/phase_lobe.h"

#include "util/vmf.h"

namespace vp {

PreparedHgLobe prepare_hg_lobe(const Lobe &l) {
    const HgLobe h = hg_lobe_from_moments(lobe_m1(l), lobe_m2(l));
    return {l.mu, h.h, h.alpha};
}

}  // namespace vp
