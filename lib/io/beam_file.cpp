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

void BeamWriter::write_batch(const Beam *beams, size_t n, uint64_t paths) {
    write_path_batch(out_, FileKind::Beams, kBeamRecordBytes, meta_, beams, n, paths, buf_, encode_beam,
                     kBeamMinor);
}

BeamSet read_beams(const std::string &path) {
    InputStream in(path);
    return read_beams(in);
}

BeamSet read_beams(InputStream &in) {
    return read_all_batches<BeamSet, BeamBatch, BeamReader>(in, &BeamSet::beams, &BeamBatch::beams);
}

}  // namespace vp
