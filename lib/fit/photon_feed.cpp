#include "fit/photon_feed.h"

#include "util/signals.h"

namespace vp {

template <class Sink>
uint64_t PhotonFeed::pull(uint64_t n, Sink &&sink) {
    uint64_t got = 0;
    while (got < n && !exhausted() && !interrupted()) {
        if (!src_->next(batch_)) {
            done_ = true;
            break;
        }
        if (batches_++ == 0) meta_ = batch_.meta;
        paths_ += batch_.paths;
        points_.resize(batch_.photons.size());
        for (size_t i = 0; i < batch_.photons.size(); ++i) {
            const Photon &p = batch_.photons[i];
            points_[i] = weighted_point(p);
            if (p.flags & kPhotonSurface) {  // not a scattering event in a medium
                points_[i].w = 0;
                points_[i].phi = glm::vec3(0.f);
                ++surface_;
                continue;
            }
            if (volume_ == 0) lo_ = hi_ = p.pos;
            lo_ = glm::min(lo_, p.pos);
            hi_ = glm::max(hi_, p.pos);
            power_ += glm::dvec3(p.power);
            ++volume_;
        }
        photons_ += batch_.photons.size();
        got += batch_.photons.size();
        sink(points_);
    }
    return got;
}

uint64_t PhotonFeed::read_points(uint64_t n, std::vector<WeightedPoint> &out) {
    // Growing by doubling would touch every page twice: reserve what the request or, for a
    // regular file, the bytes left can hold (40 bytes a photon record).
    uint64_t want = n;
    if (auto left = src_->bytes_left()) want = std::min<uint64_t>(want, *left / kPhotonRecordBytes);
    if (max_) want = std::min<uint64_t>(want, max_ - std::min(max_, photons_ + aside_));
    if (want < (uint64_t(1) << 32)) out.reserve(out.size() + size_t(want) + kDefaultBatchPhotons);
    return pull(n, [&](const std::vector<WeightedPoint> &p) { out.insert(out.end(), p.begin(), p.end()); });
}

uint64_t PhotonFeed::set_aside(uint64_t n, std::vector<WeightedPoint> &out) {
    const uint64_t photons = photons_, paths = paths_, surface = surface_, volume = volume_;
    const glm::vec3 lo = lo_, hi = hi_;
    const glm::dvec3 power = power_;
    const uint64_t got = read_points(n, out);
    photons_ = photons, paths_ = paths, surface_ = surface, volume_ = volume;
    lo_ = lo, hi_ = hi, power_ = power;
    aside_ += got;
    return got;
}

uint64_t PhotonFeed::insert(uint64_t n, CellTree &tree) {
    uint64_t got = pull(n, [&](const std::vector<WeightedPoint> &p) { tree.insert(p, false); });
    tree.refresh();
    return got;
}

}  // namespace vp
