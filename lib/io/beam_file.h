// The photon-beams format (formats/beams.md): the light-path segments inside media, in
// batches like the photons format (same unit, own magic), so `cat a b > c` merges two runs
// and flux = stored power / (emitted paths summed over all batches).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "io/format_common.h"
#include "io/path_batches.h"

namespace vp {

// A segment x(t) = start + t dir, t in [0, length], of a light path in a medium.
// power is the path throughput at the start [W per emitted path]; in a homogeneous medium the
// segment's length was drawn from the throughput-weighted mixture of the channels'
// transmittances, so a consumer weights the beam at distance t by T(t) / P(length > t)
// (formats/beams.md §Estimating). kBeamGrid: the segment is a delta-tracking flight through
// the grid medium `medium`, sigma_s and sigma_t are its coefficients at density 1, and the
// weights need the scene's grid (formats/beams.md §Grid media).
struct Beam {
    glm::vec3 start{0.f};
    glm::vec3 dir{0.f, 0.f, 1.f};
    float length = 0;
    glm::vec3 power{0.f};
    glm::vec3 sigma_s{0.f}, sigma_t{0.f};  // the medium's coefficients [1/scene unit]
    uint16_t depth = 0;                    // interactions before the segment starts
    uint16_t flags = 0;                    // kBeamCaustic, kBeamGrid
    uint32_t medium = 0;                   // index of the medium in the scene
};

constexpr uint32_t kBeamRecordBytes = 72;
constexpr uint16_t kBeamCaustic = 1u << 1;  // a specular interaction before (kPhotonCaustic's bit)
constexpr uint16_t kBeamGrid = 1u << 2;     // drawn by delta tracking in a grid medium (1.1)
constexpr uint16_t kBeamMinor = 1;          // the minor version beams files are written in

void encode_beam(const Beam &b, unsigned char *out);
Beam decode_beam(const unsigned char *in, uint64_t index, const std::string &what);

struct BeamBatch {
    Metadata meta;
    uint64_t paths = 0;
    std::vector<Beam> beams;
};

// Every batch is checked in full before next() returns it; the same path-count rules as
// photon batches (formats/beams.md).
class BeamReader {
public:
    explicit BeamReader(InputStream &in) : r_(in, FileKind::Beams, kBeamRecordBytes, "beams") {}
    bool next(BeamBatch &batch) { return r_.next(batch.meta, batch.paths, batch.beams, decode_beam); }
    size_t batches() const { return r_.batches(); }
    const UnitHeader &last_header() const { return r_.last_header(); }

private:
    PathBatchReader r_;
};

class BeamWriter {
public:
    BeamWriter(OutputFile &out, Metadata meta) : out_(out), meta_(std::move(meta)) {}
    void write_batch(const Beam *beams, size_t n, uint64_t paths);
    void write_batch(const std::vector<Beam> &b, uint64_t paths) { write_batch(b.data(), b.size(), paths); }

private:
    OutputFile &out_;
    Metadata meta_;
    std::vector<unsigned char> buf_;
};

struct BeamSet {
    Metadata meta;
    uint64_t paths = 0;
    size_t batches = 0;
    std::vector<Beam> beams;
    double flux_scale() const { return paths ? 1.0 / double(paths) : 0.0; }
};

BeamSet read_beams(const std::string &path);
BeamSet read_beams(InputStream &in);

}  // namespace vp
