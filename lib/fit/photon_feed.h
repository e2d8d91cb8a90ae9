// Photons for the fit, read progressively: whole batches from a file or a pipe (so the flux
// normalisation by emitted paths stays exact), either collected for the kd-tree build or binned
// straight into a tree batch by batch, so memory holds one batch whatever the stream length.
#pragma once
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fit/cells.h"
#include "io/photon_file.h"
#include "io/stream.h"

namespace vp {

class PhotonSource {
public:
    virtual ~PhotonSource() = default;
    // false at the end of input.
    virtual bool next(PhotonBatch &batch) = 0;
    virtual std::string name() const = 0;
    // Bytes left in the input, when known (regular files).
    virtual std::optional<uint64_t> bytes_left() const { return std::nullopt; }
    // Nothing more will be read: a pipe is closed, so that its writer stops now.
    virtual void release() {}
};

// A photon file or pipe ("-" is stdin).
class PhotonFileSource : public PhotonSource {
public:
    explicit PhotonFileSource(const std::string &path) : in_(path), reader_(in_) {}
    bool next(PhotonBatch &batch) override { return reader_.next(batch); }
    std::string name() const override { return in_.name(); }
    std::optional<uint64_t> bytes_left() const override { return in_.remaining(); }
    void release() override { in_.release(); }

private:
    InputStream in_;
    PhotonReader reader_;
};

// Batches held in memory (tests).
class PhotonMemorySource : public PhotonSource {
public:
    explicit PhotonMemorySource(std::vector<PhotonBatch> b) : batches_(std::move(b)) {}
    bool next(PhotonBatch &batch) override {
        if (i_ >= batches_.size()) return false;
        batch = batches_[i_++];
        return true;
    }
    std::string name() const override { return "(memory)"; }

private:
    std::vector<PhotonBatch> batches_;
    size_t i_ = 0;
};

class PhotonFeed {
public:
    // max_photons: stop reading once this many have been read (0: no limit). Limits are met
    // with whole batches, so the count may go over by less than one batch.
    explicit PhotonFeed(std::unique_ptr<PhotonSource> src, uint64_t max_photons = 0)
        : src_(std::move(src)), max_(max_photons) {}

    // Reads whole batches until at least n more photons were read (or input or limit ends);
    // appends them to `out`. Returns the number read.
    uint64_t read_points(uint64_t n, std::vector<WeightedPoint> &out);
    // Same, binning each batch into `tree` as it arrives.
    uint64_t insert(uint64_t n, CellTree &tree);
    // The first n photons of the input, exactly (or all there are), for the caller alone
    // (held-out photons): they count towards max_photons, but not in the photons, bounds or
    // power below, nor their batches in the paths, so what the fit sees is normalised as if
    // they had never been read (the rest of the batch that crosses n is read for the fit) ...
    uint64_t set_aside(uint64_t n, std::vector<WeightedPoint> &out);
    // ... until they are given back: binned into `tree` and counted as if read now.
    void give_back(const std::vector<WeightedPoint> &held, CellTree &tree);

    // At most how many photons the input can still give: --max-photons' rest, and a regular
    // file's bytes left over the record size; none when neither is known (a pipe, no limit).
    std::optional<uint64_t> photons_at_most() const;
    bool exhausted() const { return done_ || (max_ && read_.photons + aside_.photons >= max_); }
    uint64_t photons() const { return read_.photons; }
    uint64_t paths() const { return read_.paths; }
    size_t batches() const { return batches_; }
    double inv_paths() const { return read_.paths ? 1.0 / double(read_.paths) : 0.0; }
    const Metadata &meta() const { return meta_; }  // of the first batch
    std::string name() const { return src_->name(); }
    // Surface photons (kPhotonSurface) are read but not fitted: the model is of scattering
    // events in media. The bounds and power below are of the volume photons.
    uint64_t surface_photons() const { return read_.surface; }
    uint64_t volume_photons() const { return read_.volume; }
    // Bounds of every volume photon read so far (lo > hi before the first).
    glm::vec3 lo() const { return read_.lo; }
    glm::vec3 hi() const { return read_.hi; }
    glm::dvec3 power() const { return read_.power; }  // Σ stored RGB power of the volume photons read

private:
    struct Counts {
        uint64_t photons = 0, paths = 0, surface = 0, volume = 0;
        glm::vec3 lo{1.f}, hi{-1.f};
        glm::dvec3 power{0.0};
        void add_volume(const Photon &p);
        void add(const Counts &o);
    };
    // Who reads: the fit (counted in read_, whole batches, the set-aside's leftover first) or
    // set_aside (counted in aside_, exactly the photons asked for).
    enum class Reader { Fit, Aside };
    template <class Sink>
    uint64_t pull(uint64_t n, Reader who, Sink &&sink);
    uint64_t read_into(uint64_t n, Reader who, std::vector<WeightedPoint> &out);
    std::unique_ptr<PhotonSource> src_;
    uint64_t max_ = 0;
    Counts read_, aside_;
    size_t batches_ = 0;
    bool done_ = false;
    Metadata meta_;
    PhotonBatch batch_;
    std::vector<WeightedPoint> points_;
    std::vector<WeightedPoint> pending_;  // read past a set-aside, in read_, not yet handed out
};

}  // namespace vp
