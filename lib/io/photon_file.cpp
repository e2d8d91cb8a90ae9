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

bool PhotonReader::next(PhotonBatch &batch) {
    if (batches_ > 0 && in_.at_eof()) return false;
    std::string what = in_.name() + strprintf(": batch %zu", batches_ + 1);
    UnitHeader h = read_unit_header(in_, FileKind::Photons, kPhotonRecordBytes, what);
    batch.meta = h.meta;
    batch.paths = h.aux;
    // Checked here, in the reader every tool uses, so no tool can divide by a wrapped or zero
    // path count: flux is power / (paths summed over the batches).
    if (h.record_count > 0 && h.aux == 0)
        throw FormatError(Fault::Header, what + ": photons stored but 0 emitted paths");
    if (h.aux > UINT64_MAX - paths_)
        throw FormatError(Fault::Header, what + ": emitted paths summed over the batches overflow 2^64");
    batch.photons.clear();
    read_unit_records(in_, h, what, [&](uint64_t i, const unsigned char *rec) {
        batch.photons.push_back(decode_photon(rec, i, what));
    });
    paths_ += h.aux;
    last_ = std::move(h);
    ++batches_;
    return true;
}

void PhotonWriter::write_batch(const Photon *photons, size_t n, uint64_t paths) {
    UnitHeader h;
    h.kind = FileKind::Photons;
    h.record_bytes = kPhotonRecordBytes;
    h.record_count = n;
    h.aux = paths;
    h.meta = meta_;
    buf_.resize(n * kPhotonRecordBytes);
    for (size_t i = 0; i < n; ++i) encode_photon(photons[i], &buf_[i * kPhotonRecordBytes]);
    write_unit(out_, h, buf_.data(), buf_.size());
}

PhotonSet read_photons(const std::string &path) {
    InputStream in(path);
    return read_photons(in);
}

PhotonSet read_photons(InputStream &in) {
    PhotonReader reader(in);
    PhotonSet set;
    PhotonBatch b;
    while (reader.next(b)) {
        if (set.batches == 0) set.meta = b.meta;
        set.paths += b.paths;
        set.photons.insert(set.photons.end(), b.photons.begin(), b.photons.end());
        ++set.batches;
    }
    if (set.paths == 0 && !set.photons.empty())
        throw FormatError(Fault::Header, in.name() + ": photons stored but 0 emitted paths in all batches");
    return set;
}

}  // namespace vp
