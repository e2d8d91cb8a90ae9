// The photons format (formats/photons.md): a sequence of self-describing batches, so that
// `cat a b > c` is a valid merged file and producers can stream without knowing the total.
// Photon flux = stored power / (emitted paths summed over all batches).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "io/format_common.h"
#include "io/path_batches.h"

namespace vp {

enum PhotonFlags : uint16_t {
    kPhotonSurface = 1u << 0,  // stored on a surface (else: a scattering event in a medium)
    kPhotonCaustic = 1u << 1,  // the path had at least one specular interaction before
    // Surface photons only: every interaction before was specular (a pure L S+ D caustic);
    // final gathering takes these from the map and the rest through its gather rays.
    kPhotonPureCaustic = 1u << 2,
};

struct Photon {
    glm::vec3 pos{0.f};
    glm::vec3 power{0.f};          // RGB, un-normalised path throughput [W per emitted path]
    glm::vec3 dir{0.f, 0.f, 1.f};  // unit direction of travel on arrival
    uint16_t depth = 0;            // interactions before this one (0 = first event after the light)
    uint16_t flags = 0;
};

constexpr uint32_t kPhotonRecordBytes = 40;
constexpr size_t kDefaultBatchPhotons = 1u << 16;

struct PhotonBatch {
    Metadata meta;
    uint64_t paths = 0;  // light paths emitted to produce this batch
    std::vector<Photon> photons;
};

void encode_photon(const Photon &p, unsigned char *out);
Photon decode_photon(const unsigned char *in, uint64_t index, const std::string &what);

// Streams batches from a file or pipe. Every batch is checked in full (header CRC, record
// values, payload CRC) before next() returns it.
class PhotonReader {
public:
    explicit PhotonReader(InputStream &in) : r_(in, FileKind::Photons, kPhotonRecordBytes, "photons") {}
    // false at a clean end of input; the path-count rules of io/path_batches.h.
    bool next(PhotonBatch &batch) { return r_.next(batch.meta, batch.paths, batch.photons, decode_photon); }
    size_t batches() const { return r_.batches(); }
    const UnitHeader &last_header() const { return r_.last_header(); }

private:
    PathBatchReader r_;
};

class PhotonWriter {
public:
    // meta: written into every batch header (scene, seed, provenance...).
    PhotonWriter(OutputFile &out, Metadata meta) : out_(out), meta_(std::move(meta)) {}
    void write_batch(const Photon *photons, size_t n, uint64_t paths);
    void write_batch(const std::vector<Photon> &p, uint64_t paths) { write_batch(p.data(), p.size(), paths); }
    const Metadata &meta() const { return meta_; }

private:
    OutputFile &out_;
    Metadata meta_;
    std::vector<unsigned char> buf_;
};

// A whole photon file in memory: the first batch's metadata, the summed paths.
struct PhotonSet {
    Metadata meta;
    uint64_t paths = 0;
    size_t batches = 0;
    std::vector<Photon> photons;
    // Scale from stored power to flux (1/paths).
    double flux_scale() const { return paths ? 1.0 / double(paths) : 0.0; }
};

PhotonSet read_photons(const std::string &path);
PhotonSet read_photons(InputStream &in);

}  // namespace vp
