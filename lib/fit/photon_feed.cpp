#include "fit/photon_feed.h"

#include "util/huge_pages.h"
#include "util/signals.h"

namespace vp {

void PhotonFeed::Counts::add_volume(const Photon &p) {
    if (volume == 0) lo = hi = p.pos;
    lo = glm::min(lo, p.pos);
    hi = glm::max(hi, p.pos);
    power += glm::dvec3(p.power);
    ++volume;
}

void PhotonFeed::Counts::add(const Counts &o) {
    if (o.volume) {
        lo = volume ? glm::min(lo, o.lo) : o.lo;
        hi = volume ? glm::max(hi, o.hi) : o.hi;
    }
    photons += o.photons, paths += o.paths, surface += o.surface, volume += o.volume;
    power += o.power;
}

template <class Sink>
uint64_t PhotonFeed::pull(uint64_t n, Reader who, Sink &&sink) {
    // The fit's reads take whole batches; the held-out photons are exactly the first n.
    const bool exact = who == Reader::Aside;
    Counts &into = exact ? aside_ : read_;
    uint64_t got = 0;
    if (!exact && !pending_.empty()) {  // counted when read
        got = pending_.size();
        sink(pending_);
        pending_.clear();
    }
    while (got < n && !exhausted() && !interrupted()) {
        if (!src_->next(batch_)) {
            done_ = true;
            break;
        }
        if (batches_++ == 0) meta_ = batch_.meta;
        into.paths += batch_.paths;
        // With `exact`, the photons past n go to the next reader: read now (their batch's
        // paths stay with `into`), handed out first by the next pull into read_.
        const size_t all = batch_.photons.size();
        const size_t keep = exact ? size_t(std::min<uint64_t>(all, n - got)) : all;
        points_.resize(all);
        for (size_t i = 0; i < all; ++i) {
            const Photon &p = batch_.photons[i];
            Counts &c = i < keep ? into : read_;
            points_[i] = weighted_point(p);
            if (p.flags & kPhotonSurface) {  // not a scattering event in a medium
                points_[i].w = 0;
                points_[i].phi = glm::vec3(0.f);
                ++c.surface;
                continue;
            }
            c.add_volume(p);
        }
        into.photons += keep;
        read_.photons += all - keep;
        got += keep;
        if (keep < all) {
            pending_.assign(points_.begin() + ptrdiff_t(keep), points_.end());
            points_.resize(keep);
        }
        sink(points_);
    }
    // At --max-photons a streaming writer (photon-shoot --stream) is told at once, so that it
    // stops shooting photons no one will read while the fit runs.
    if (max_ && exhausted()) src_->release();
    return got;
}

uint64_t PhotonFeed::read_into(uint64_t n, Reader who, std::vector<WeightedPoint> &out) {
    // Growing by doubling would touch every page twice: reserve what the request or, for a
    // regular file, the bytes left can hold (40 bytes a photon record).
    uint64_t want = n;
    if (auto left = src_->bytes_left()) want = std::min<uint64_t>(want, *left / kPhotonRecordBytes);
    const uint64_t so_far = read_.photons + aside_.photons;
    if (max_) want = std::min<uint64_t>(want, max_ - std::min(max_, so_far));
    if (want < (uint64_t(1) << 32)) reserve_huge(out, out.size() + size_t(want) + kDefaultBatchPhotons);
    return pull(n, who,
                [&](const std::vector<WeightedPoint> &p) { out.insert(out.end(), p.begin(), p.end()); });
}

uint64_t PhotonFeed::read_points(uint64_t n, std::vector<WeightedPoint> &out) {
    return read_into(n, Reader::Fit, out);
}

std::optional<uint64_t> PhotonFeed::photons_at_most() const {
    std::optional<uint64_t> n;
    if (auto left = src_->bytes_left()) n = *left / kPhotonRecordBytes + pending_.size();
    const uint64_t so_far = read_.photons + aside_.photons;
    if (max_) n = std::min<uint64_t>(n.value_or(max_), max_ - std::min(max_, so_far) + pending_.size());
    return n;
}

uint64_t PhotonFeed::set_aside(uint64_t n, std::vector<WeightedPoint> &out) {
    return read_into(n, Reader::Aside, out);
}

void PhotonFeed::give_back(const std::vector<WeightedPoint> &held, CellTree &tree) {
    tree.insert(held);
    read_.add(aside_);
    aside_ = Counts();
}

uint64_t PhotonFeed::insert(uint64_t n, CellTree &tree) {
    uint64_t got = pull(n, Reader::Fit, [&](const std::vector<WeightedPoint> &p) { tree.insert(p, false); });
    tree.refresh();
    return got;
}

}  // namespace vp
