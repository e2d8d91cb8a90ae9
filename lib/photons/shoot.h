// Running many light paths in parallel with a deterministic result: paths are traced in
// fixed-size chunks of consecutive path indices (TBB pipeline), and the results are
// consumed strictly in path order. Batches therefore hold the same photons, cut at the same
// paths, whatever the thread count.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "photons/tracer.h"

namespace vp {

enum class ShootStop {
    Photons,  // after exactly `count` medium photons (the path of the last one is counted)
    Paths,    // after `count` emitted paths
    Stream,   // never: until the sink throws (PipeClosed when the reader goes away)
};

// A stream's batches are smaller than a file's: a reader stops at a batch boundary, so its
// --max-photons is met to within a batch (at 64K photons a 1M-photon fit read 5% more).
constexpr size_t kStreamBatchPhotons = size_t(1) << 13;

struct ShootOptions {
    ShootStop stop = ShootStop::Photons;
    uint64_t count = 1000000;
    uint32_t chunk_paths = 1024;                  // part of the output's identity: keep fixed
    size_t batch_photons = kDefaultBatchPhotons;  // a batch closes at the first chunk end after this
    uint64_t batch_max_paths = 1u << 22;          // ...or after this many paths (sparse media)
    bool progress = true;
    // Called before each chunk is traced; it may throw to end the run. A stream's writer
    // throws PipeClosed from it once its reader has gone, so that no photons are shot for
    // nobody (the sink's write would only fail a batch later).
    std::function<void()> before_chunk;
};

struct ShootStats {
    uint64_t paths = 0, photons = 0, surface_photons = 0, beams = 0, batches = 0;
    double seconds = 0;
};

// Receives each batch: medium photons, surface photons (empty unless enabled), and the
// number of paths emitted to produce both.
using BatchSink = std::function<void(const std::vector<Photon> &medium, const std::vector<Photon> &surface,
                                     uint64_t paths)>;

// Receives, just before each batch's BatchSink call, the photon beams of the same paths.
using BeamSink = std::function<void(const std::vector<Beam> &beams, uint64_t paths)>;

// With a beam sink, the tracer also keeps beams; a batch's beams are those of every path it
// counts (with --photons, the whole last path, though its photons after the count are cut).
ShootStats shoot_photons(const PhotonTracer &tracer, const ShootOptions &opt, const BatchSink &sink,
                         const BeamSink &beam_sink = {});

}  // namespace vp
