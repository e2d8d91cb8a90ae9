#include "render/surface_photons.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "render/bre.h"

namespace vp {

namespace {
// Leaves of 32 photons: a lookup finds 60-250 photons, which whole leaves cover with less
// traversal than leaves of 8, and the build has two levels fewer (measured 12% faster
// lookups, 20% faster build on fogroom's 1.4M global photons).
constexpr uint32_t kLeafPhotons = 32;
constexpr float kGuessArea = 1.3f;
}  // namespace

SurfacePhotonMap::SurfacePhotonMap(const PhotonSet &set, const SurfacePhotonOptions &opt) : opt_(opt) {
    const float scale = float(set.flux_scale());
    const uint16_t bit = opt.pure_caustics ? kPhotonPureCaustic : kPhotonCaustic;
    size_t caustics = 0, all = 0;
    for (const Photon &p : set.photons) {
        all += (p.flags & kPhotonSurface) != 0;
        caustics += (p.flags & kPhotonSurface) && (p.flags & bit);
    }
    caustic_.pos.reserve(caustics);
    caustic_.arrivals.reserve(caustics);
    global_.pos.reserve(all - caustics);
    global_.arrivals.reserve(all - caustics);
    for (const Photon &p : set.photons)
        if (p.flags & kPhotonSurface) {
            Map &m = (p.flags & bit) ? caustic_ : global_;
            m.pos.push_back(p.pos);
            m.arrivals.push_back({p.power * scale, p.dir});
        }
    caustic_.build();
    global_.build();
}

void SurfacePhotonMap::Map::build() {
    kd = PointKdTree(pos, kLeafPhotons);
    std::vector<Arrival> a(arrivals.size());
    for (size_t i = 0; i < kd.order().size(); ++i) a[i] = arrivals[kd.order()[i]];
    arrivals.swap(a);
    std::vector<glm::vec3>().swap(pos);  // kd holds its own copy, in tree order
}

namespace {
// The k-th squared distance of the calling thread's last lookup in each map. A stale entry
// (a map freed and another built at its address) costs time, never a different estimate.
float &radius_hint(const void *map) {
    constexpr int kSlots = 4;
    thread_local std::array<std::pair<const void *, float>, kSlots> cache{};
    thread_local unsigned next = 0;
    for (auto &c : cache)
        if (c.first == map) return c.second;
    auto &c = cache[next++ % kSlots];
    c = {map, 0.f};
    return c.second;
}
}  // namespace

glm::dvec3 SurfacePhotonMap::Map::irradiance(const glm::dvec3 &p, const glm::dvec3 &n, uint32_t k,
                                             double max_radius) const {
    if (kd.size() == 0 || k == 0) return glm::dvec3(0.0);
    thread_local std::vector<PointKdTree::Hit> hits;
    thread_local std::vector<PointKdTree::Neighbour> nb;
    const float max2 =
        max_radius > 0 ? float(max_radius * max_radius) : std::numeric_limits<float>::infinity();
    const glm::vec3 q(p);
    float &hint = radius_hint(this);
    bool found = false;
    // 1.3 times the area of the last disc holds k photons unless the density drops by a
    // quarter (twice the area found 2k photons a lookup for 1.3% fewer misses: 15% slower); a
    // miss retries with 4 times the area, twice, before the full search. More than 16 k photons
    // in a disc means the guess came from a much sparser region: the full search then.
    float bound = std::min(kGuessArea * hint, max2);
    for (int attempt = 0; hint > 0 && attempt < 3 && !found; ++attempt, bound = std::min(4 * bound, max2)) {
        if (!kd.within(q, bound, hits, size_t(16) * k)) break;
        found = hits.size() >= k || bound == max2;
    }
    if (!found) {
        kd.knn(q, k, nb, max2);
        if (nb.empty()) return glm::dvec3(0.0);
        if (nb.size() < k && std::isinf(max2)) return glm::dvec3(0.0);
        // Everything up to the k-th distance, ties at it included.
        kd.within(q, nb.size() == k ? std::nextafter(nb.back().dist2, max2) : max2, hits);
        if (nb.size() == k && hits.size() < k) kd.within(q, max2, hits);  // nextafter rounded onto max2
    }
    if (hits.empty()) return glm::dvec3(0.0);
    // The k-th distance from a copy of the distances, then the photons inside it summed in
    // the order kd.within found them: that order depends on q alone (the search's depth-first
    // order, whatever its radius), so the sum does not depend on the guess either, without
    // the cost of sorting. Which of several photons tied at the k-th distance counts does not
    // matter: photons at the rim weigh nothing.
    float kth = 0;
    if (hits.size() >= k) {
        thread_local std::vector<float> d2;
        d2.resize(hits.size());
        for (size_t i = 0; i < hits.size(); ++i) d2[i] = hits[i].dist2;
        std::nth_element(d2.begin(), d2.begin() + (k - 1), d2.end());
        kth = d2[k - 1];
    }
    // The radius is the k-th distance (or the limit).
    const double r2 = hits.size() >= k ? double(kth) : double(max2);
    if (!(r2 > 0) || std::isinf(r2)) return glm::dvec3(0.0);
    hint = float(r2);
    const double inv_r2 = 1 / r2;
    const glm::vec3 nf(n);
    glm::dvec3 e(0.0);
    for (const auto &x : hits) {
        if (!(double(x.dist2) < r2)) continue;  // beyond the k-th, or on the rim
        const Arrival &a = arrivals[x.slot];
        if (glm::dot(a.dir, nf) >= 0) continue;  // arrived from the other side
        e += glm::dvec3(a.power) * biweight_2d(double(x.dist2) * inv_r2);
    }
    return e * inv_r2;
}

glm::dvec3 SurfacePhotonMap::irradiance(const glm::dvec3 &p, const glm::dvec3 &n) const {
    return caustic_.irradiance(p, n, opt_.k, opt_.max_radius) +
           global_.irradiance(p, n, opt_.global_k, opt_.max_radius);
}

}  // namespace vp
