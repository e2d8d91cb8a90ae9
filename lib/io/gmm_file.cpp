#include "io/gmm_file.h"

#include <cmath>

#include "io/binio.h"

namespace vp {

namespace {
void to_floats(const Gaussian &g, float v[13]) {
    for (int i = 0; i < 3; ++i) {
        v[i] = float(g.power[i]);
        v[3 + i] = float(g.mean[i]);
    }
    for (int i = 0; i < 6; ++i) v[6 + i] = float(g.cov.data()[i]);
    v[12] = float(g.weight);
}

// Empty if fine, else why not.
const char *check_floats(const float v[13]) {
    if (!all_finite(v, 13)) return "NaN or infinite value";
    if (v[0] < 0 || v[1] < 0 || v[2] < 0) return "negative power";
    if (v[12] < 0) return "negative weight";
    Sym3 c{v[6], v[7], v[8], v[9], v[10], v[11]};
    if (!is_positive_definite(c)) return "covariance is not positive definite";
    return nullptr;
}
}  // namespace

void encode_gaussian(const Gaussian &g, unsigned char *o, size_t index) {
    float v[13];
    to_floats(g, v);
    if (const char *why = check_floats(v)) fail("cannot write Gaussian %zu: %s", index, why);
    for (int i = 0; i < 13; ++i) le::put_f32(o + 4 * i, v[i]);
}

Gaussian decode_gaussian(const unsigned char *b, uint64_t index, const std::string &what, const char *noun) {
    float v[13];
    for (int i = 0; i < 13; ++i) v[i] = le::get_f32(b + 4 * i);
    if (const char *why = check_floats(v))
        throw FormatError(Fault::Record,
                          what + strprintf(": %s %llu: %s", noun, (unsigned long long)index, why));
    Gaussian g;
    g.power = {v[0], v[1], v[2]};
    g.mean = {v[3], v[4], v[5]};
    g.cov = {v[6], v[7], v[8], v[9], v[10], v[11]};
    g.weight = v[12];
    return g;
}

Gmm read_gmm(InputStream &in, UnitHeader *header) {
    UnitHeader h = read_unit_header(in, FileKind::Gmm, kGaussianRecordBytes, in.name());
    if (header) *header = h;
    Gmm gmm;
    gmm.meta = h.meta;
    read_unit_records(in, h, in.name(), [&](uint64_t i, const unsigned char *rec) {
        gmm.components.push_back(decode_gaussian(rec, i, in.name()));
    });
    if (!in.at_eof())
        throw FormatError(Fault::Header, in.name() + ": unexpected data after the end of the GMM");
    return gmm;
}

Gmm read_gmm(const std::string &path) {
    InputStream in(path);
    return read_gmm(in);
}

void write_gmm(const std::string &path, const Gmm &gmm, bool force) {
    UnitHeader h;
    h.kind = FileKind::Gmm;
    h.record_bytes = kGaussianRecordBytes;
    h.record_count = gmm.components.size();
    h.meta = gmm.meta;
    std::vector<unsigned char> buf(gmm.components.size() * kGaussianRecordBytes);
    for (size_t i = 0; i < gmm.components.size(); ++i)
        encode_gaussian(gmm.components[i], &buf[i * kGaussianRecordBytes], i);
    OutputFile out(path, force);
    write_unit(out, h, buf.data(), buf.size());
    out.commit();
}

}  // namespace vp
