#include "io/photon_file.h"

#include <algorithm>
#include <cmath>

#include "io/binio.h"

namespace vp {

void encode_photon(const Photon &p, unsigned char *o) {
    for (int i = 0; i < 3; ++i) {
        le::put_f32(o + 4 * i, p.pos[i]);
        le::put_f32(o + 12 + 4 * i, p.power[i]);
        le::put_f32(o + 24 + 4 * i, p.dir[i]);
    }
    le::put_u16(o + 36, p.depth);
    le::put_u16(o + 38, p.flags);
}

Photon decode_photon(const unsigned char *b, uint64_t index, const std::string &what) {
    float v[9];
    for (int i = 0; i < 9; ++i) v[i] = le::get_f32(b + 4 * i);
    auto bad = [&](const char *why) {
        throw FormatError(Fault::Record,
                          what + strprintf(": photon %llu: %s", (unsigned long long)index, why));
    };
    if (!all_finite(v, 9)) bad("NaN or infinite value");
    if (v[3] < 0 || v[4] < 0 || v[5] < 0) bad("negative power");
    double len = std::sqrt(double(v[6]) * v[6] + double(v[7]) * v[7] + double(v[8]) * v[8]);
    if (std::fabs(len - 1.0) > 1e-3) bad("direction is not a unit vector");
    Photon p;
    p.pos = {v[0], v[1], v[2]};
    p.power = {v[3], v[4], v[5]};
    p.dir = {v[6], v[7], v[8]};
    p.depth = le::get_u16(b + 36);
    p.flags = le::get_u16(b + 38);
    return p;
}

void PhotonWriter::write_batch(const Photon *photons, size_t n, uint64_t paths) {
    write_path_batch(out_, FileKind::Photons, kPhotonRecordBytes, meta_, photons, n, paths, buf_,
                     encode_photon);
}

PhotonSet read_photons(const std::string &path) {
    InputStream in(path);
    return read_photons(in);
}

PhotonSet read_photons(InputStream &in) {
    return read_all_batches<PhotonSet, PhotonBatch, PhotonReader>(in, &PhotonSet::photons,
                                                                  &PhotonBatch::photons);
}

}  // namespace vp
