#include "io/gmm_file.h"

#include <algorithm>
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

namespace {
// Octahedral map of the unit sphere onto [-1, 1]^2 (Cigolle et al. 2014): every pair decodes
// to a direction, so the lobe has no invalid bit patterns besides its concentration.
float fold(float a, float b) { return (1 - std::fabs(b)) * (a >= 0 ? 1.f : -1.f); }

uint16_t oct_u16(float v) { return uint16_t(std::lround((std::clamp(v, -1.f, 1.f) * 0.5 + 0.5) * 65535.0)); }
}  // namespace

void encode_lobe(const Lobe &l, unsigned char *o, size_t index) {
    const float kappa = float(l.kappa);
    if (!std::isfinite(kappa) || kappa < 0)
        fail("cannot write Gaussian %zu: lobe concentration is negative or not finite", index);
    if (!(l.alpha >= 0 && l.alpha <= 1))
        fail("cannot write Gaussian %zu: lobe weight is not in [0, 1]", index);
    const double n1 = std::fabs(l.mu.x) + std::fabs(l.mu.y) + std::fabs(l.mu.z);
    const glm::dvec3 p = n1 > 0 ? l.mu / n1 : glm::dvec3(0, 0, 1);
    float x = float(p.x), y = float(p.y);
    if (p.z < 0) {
        const float fx = fold(x, y), fy = fold(y, x);
        x = fx;
        y = fy;
    }
    le::put_f32(o, kappa);
    le::put_u16(o + 4, oct_u16(x));
    le::put_u16(o + 6, oct_u16(y));
    le::put_u16(o + 8, uint16_t(std::lround(l.alpha * 65535.0)));
}

Lobe decode_lobe(const unsigned char *b, uint64_t index, const std::string &what, const char *noun) {
    const float kappa = le::get_f32(b);
    if (!std::isfinite(kappa) || kappa < 0)
        throw FormatError(Fault::Record,
                          what + strprintf(": %s %llu: lobe concentration is negative or not finite", noun,
                                           (unsigned long long)index));
    float x = float(le::get_u16(b + 4) / 65535.0 * 2 - 1), y = float(le::get_u16(b + 6) / 65535.0 * 2 - 1);
    const float z = 1 - std::fabs(x) - std::fabs(y);
    if (z < 0) {
        const float fx = fold(x, y), fy = fold(y, x);
        x = fx;
        y = fy;
    }
    Lobe l;
    l.mu = glm::normalize(glm::dvec3(x, y, z));
    l.kappa = kappa;
    l.alpha = le::get_u16(b + 8) / 65535.0;
    return l;
}

void encode_lobes(const Gaussian &g, unsigned char *o, size_t index) {
    if (!(g.direct >= 0 && g.direct <= 1))
        fail("cannot write Gaussian %zu: direct fraction is not in [0, 1]", index);
    le::put_u16(o, uint16_t(std::lround(g.direct * 65535.0)));
    encode_lobe(g.direct_lobe, o + 2, index);
    encode_lobe(g.lobe, o + 2 + kLobeBytes, index);
}

void decode_lobes(const unsigned char *b, Gaussian &g, uint64_t index, const std::string &what,
                  const char *noun) {
    g.direct = le::get_u16(b) / 65535.0;
    g.direct_lobe = decode_lobe(b + 2, index, what, noun);
    g.lobe = decode_lobe(b + 2 + kLobeBytes, index, what, noun);
}

Gmm read_gmm(InputStream &in, UnitHeader *header) {
    UnitHeader h = read_unit_header(in, FileKind::Gmm, kGaussianBytes, in.name());
    if (header) *header = h;
    Gmm gmm;
    gmm.meta = h.meta;
    // A 1.0 file's records end before the lobe: its components keep the isotropic lobe.
    const bool lobes = h.record_bytes >= kGaussianRecordBytes;
    read_unit_records(in, h, in.name(), [&](uint64_t i, const unsigned char *rec) {
        gmm.components.push_back(decode_gaussian(rec, i, in.name()));
        if (lobes) decode_lobes(rec + kGaussianBytes, gmm.components.back(), i, in.name());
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
    h.minor = kGmmMinor;
    h.record_bytes = kGaussianRecordBytes;
    h.record_count = gmm.components.size();
    h.meta = gmm.meta;
    std::vector<unsigned char> buf(gmm.components.size() * kGaussianRecordBytes);
    for (size_t i = 0; i < gmm.components.size(); ++i) {
        encode_gaussian(gmm.components[i], &buf[i * kGaussianRecordBytes], i);
        encode_lobes(gmm.components[i], &buf[i * kGaussianRecordBytes + kGaussianBytes], i);
    }
    OutputFile out(path, force);
    write_unit(out, h, buf.data(), buf.size());
    out.commit();
}

}  // namespace vp
