#include "io/beam_file.h"

#include <cmath>

#include "io/binio.h"

namespace vp {

void encode_beam(const Beam &b, unsigned char *o) {
    for (int i = 0; i < 3; ++i) {
        le::put_f32(o + 4 * i, b.start[i]);
        le::put_f32(o + 12 + 4 * i, b.dir[i]);
        le::put_f32(o + 28 + 4 * i, b.power[i]);
        le::put_f32(o + 40 + 4 * i, b.sigma_s[i]);
        le::put_f32(o + 52 + 4 * i, b.sigma_t[i]);
    }
    le::put_f32(o + 24, b.length);
    le::put_u16(o + 64, b.depth);
    le::put_u16(o + 66, b.flags);
    le::put_u32(o + 68, b.medium);
}

Beam decode_beam(const unsigned char *in, uint64_t index, const std::string &what) {
    float v[16];
    for (int i = 0; i < 16; ++i) v[i] = le::get_f32(in + 4 * i);
    auto bad = [&](const char *why) {
        throw FormatError(Fault::Record, what + strprintf(": beam %llu: %s", (unsigned long long)index, why));
    };
    if (!all_finite(v, 16)) bad("NaN or infinite value");
    double len = std::sqrt(double(v[3]) * v[3] + double(v[4]) * v[4] + double(v[5]) * v[5]);
    if (std::fabs(len - 1.0) > 1e-3) bad("direction is not a unit vector");
    if (v[6] < 0) bad("negative length");
    for (int c = 0; c < 3; ++c) {
        if (v[7 + c] < 0) bad("negative power");
        if (v[10 + c] < 0) bad("negative scattering coefficient");
        if (v[13 + c] < v[10 + c]) bad("extinction below scattering (negative absorption)");
    }
    Beam b;
    b.start = {v[0], v[1], v[2]};
    b.dir = {v[3], v[4], v[5]};
    b.length = v[6];
    b.power = {v[7], v[8], v[9]};
    b.sigma_s = {v[10], v[11], v[12]};
    b.sigma_t = {v[13], v[14], v[15]};
    b.depth = le::get_u16(in + 64);
    b.flags = le::get_u16(in + 66);
    b.medium = le::get_u32(in + 68);
    return b;
}

bool BeamReader::next(BeamBatch &batch) {
    if (batches_ > 0 && in_.at_eof()) return false;
    std::string what = in_.name() + strprintf(": batch %zu", batches_ + 1);
    UnitHeader h = read_unit_header(in_, FileKind::Beams, kBeamRecordBytes, what);
    batch.meta = h.meta;
    batch.paths = h.aux;
    if (h.record_count > 0 && h.aux == 0)
        throw FormatError(Fault::Header, what + ": beams stored but 0 emitted paths");
    if (h.aux > UINT64_MAX - paths_)
        throw FormatError(Fault::Header, what + ": emitted paths summed over the batches overflow 2^64");
    batch.beams.clear();
    read_unit_records(in_, h, what, [&](uint64_t i, const unsigned char *rec) {
        batch.beams.push_back(decode_beam(rec, i, what));
    });
    paths_ += h.aux;
    last_ = std::move(h);
    ++batches_;
    return true;
}

void BeamWriter::write_batch(const Beam *beams, size_t n, uint64_t paths) {
    UnitHeader h;
    h.kind = FileKind::Beams;
    h.record_bytes = kBeamRecordBytes;
    h.record_count = n;
    h.aux = paths;
    h.meta = meta_;
    buf_.resize(n * kBeamRecordBytes);
    for (size_t i = 0; i < n; ++i) encode_beam(beams[i], &buf_[i * kBeamRecordBytes]);
    write_unit(out_, h, buf_.data(), buf_.size());
}

BeamSet read_beams(const std::string &path) {
    InputStream in(path);
    return read_beams(in);
}

BeamSet read_beams(InputStream &in) {
    BeamReader reader(in);
    BeamSet set;
    BeamBatch b;
    while (reader.next(b)) {
        if (set.batches == 0) set.meta = b.meta;
        set.paths += b.paths;
        set.beams.insert(set.beams.end(), b.beams.begin(), b.beams.end());
        ++set.batches;
    }
    return set;
}

}  // namespace vp
