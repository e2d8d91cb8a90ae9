#include "render/beams.h"

#include <gtest/gtest.h>

#include <cmath>

#include "io/beam_file.h"
#include "io/stream.h"

using namespace vp;

TEST(Beams, BiweightKernelIntegratesToOneOverTheLine) {
    double sum = 0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) sum += biweight_1d(-1 + 2 * (i + 0.5) / n) * 2.0 / n;
    EXPECT_NEAR(sum, 1.0, 1e-7);
    EXPECT_EQ(biweight_1d(1.0), 0.0);
}

namespace {
// One chromatic beam along +x from (-1, 0, 0), length 2; an eye ray in the plane y = 0.1 at
// 60 degrees to it, through (0.3, 0.1, 0) at t = 1.5: closest points s = 1.3, t = 1.5, u = 0.1.
BeamSet one_beam() {
    BeamSet set;
    set.paths = 2;
    Beam b;
    b.start = {-1, 0, 0};
    b.dir = {1, 0, 0};
    b.length = 2;
    b.power = {3, 2, 1};
    b.sigma_s = {0.5f, 0.25f, 0.5f};
    b.sigma_t = {0.8f, 1.0f, 1.5f};
    set.beams.push_back(b);
    return set;
}
MediumSegment eye(double a = M_PI / 3) {
    MediumSegment s;
    s.d = glm::dvec3(std::cos(a), 0, std::sin(a));
    s.o = glm::dvec3(0.3, 0.1, 0) - 1.5 * s.d;
    s.length = 4;
    s.sigma_t = glm::dvec3(0.2, 0.3, 0.4);
    return s;
}
}  // namespace

TEST(Beams, SingleBeamMatchesItsAnalyticContribution) {
    BeamOptions opt;
    opt.radius = 0.2;
    opt.piece_radii = 1.0;  // many pieces: the closest point is counted in exactly one
    PhotonBeams pb(one_beam(), opt);
    EXPECT_EQ(pb.beam_count(), 1u);
    EstimatorStats st;
    for (double a : {M_PI / 3, M_PI / 2, 2.5}) {
        MediumSegment s = eye(a);
        glm::dvec3 got = pb.radiance(s, st);
        const double k = 0.9375 * std::pow(1 - 0.25, 2) / 0.2;  // K1(0.1 / 0.2) / r
        const glm::dvec3 phi = glm::dvec3(3, 2, 1) / 2.0, sig_s(0.5, 0.25, 0.5);
        const glm::dvec3 tb(std::exp(-0.8 * 1.3), std::exp(-1.0 * 1.3), std::exp(-1.5 * 1.3));
        const double pass = (3 * tb.x + 2 * tb.y + 1 * tb.z) / 6;
        const glm::dvec3 te = glm::exp(-s.sigma_t * 1.5);
        const glm::dvec3 want = k * sig_s * phi * tb / pass * te / (4 * M_PI) / std::sin(a);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 1e-5 * want[c]) << "angle " << a;
    }
    EXPECT_EQ(st.integrals, 3u);
    // An HG medium: the phase at the angle from the beam's direction to the way back to the eye
    // (forward scattering, g > 0, is brightest for the eye ray meeting the beam head-on: a = 2.5).
    for (double a : {M_PI / 3, 2.5}) {
        MediumSegment s = eye(a);
        const glm::dvec3 iso = pb.radiance(s, st);
        s.g = 0.6;
        const glm::dvec3 got = pb.radiance(s, st);
        const double ratio = hg_phase(0.6, -std::cos(a)) / kIsotropicPhase;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], iso[c] * ratio, 1e-9 * iso[c]) << "angle " << a;
    }
    // The eye segment ends before the closest point; a wider gap than the radius.
    MediumSegment s = eye();
    s.length = 1.4;
    EXPECT_EQ(pb.radiance(s, st), glm::dvec3(0.0));
    s = eye();
    s.o.y = 0.25;
    EXPECT_EQ(pb.radiance(s, st), glm::dvec3(0.0));
    // The closest point beyond the beam's end.
    BeamSet shorter = one_beam();
    shorter.beams[0].length = 1.2f;
    EXPECT_EQ(PhotonBeams(shorter, opt).radiance(eye(), st), glm::dvec3(0.0));
}

TEST(Beams, PerBeamRadiusIsTheLookupDistance) {
    BeamSet set;
    set.paths = 1;
    for (int i = 0; i < 5; ++i) {
        Beam b;
        b.start = {float(i) * 0.5f, -0.5f, 0};
        b.dir = {0, 1, 0};
        b.length = 1;
        b.power = {1, 1, 1};
        b.sigma_s = b.sigma_t = {1, 1, 1};
        set.beams.push_back(b);
    }
    BeamOptions opt;
    opt.lookup = 3;  // itself and two neighbours: 0.5 inside, 1.0 at both ends
    PhotonBeams pb(set, opt);
    EXPECT_NEAR(pb.mean_radius(), (1.0 + 0.5 + 0.5 + 0.5 + 1.0) / 5, 1e-6);
}

TEST(BeamFile, RoundTripAndRecordChecks) {
    BeamSet set = one_beam();
    set.beams[0].depth = 3;
    set.beams[0].flags = kBeamCaustic;
    set.beams[0].medium = 7;
    unsigned char rec[kBeamRecordBytes];
    encode_beam(set.beams[0], rec);
    Beam b = decode_beam(rec, 0, "t");
    EXPECT_EQ(b.start, set.beams[0].start);
    EXPECT_EQ(b.length, 2.f);
    EXPECT_EQ(b.sigma_t, set.beams[0].sigma_t);
    EXPECT_EQ(b.depth, 3);
    EXPECT_EQ(b.flags, kBeamCaustic);
    EXPECT_EQ(b.medium, 7u);
    auto fault = [&](Beam x) {
        encode_beam(x, rec);
        try {
            decode_beam(rec, 0, "t");
        } catch (const FormatError &e) {
            return int(e.fault);
        }
        return 0;
    };
    Beam x = set.beams[0];
    x.length = -1;
    EXPECT_EQ(fault(x), int(Fault::Record));
    x = set.beams[0];
    x.sigma_t.y = 0.1f;  // below sigma_s
    EXPECT_EQ(fault(x), int(Fault::Record));
    x = set.beams[0];
    x.power.z = NAN;
    EXPECT_EQ(fault(x), int(Fault::Record));
    x = set.beams[0];
    x.dir = {1, 1, 0};
    EXPECT_EQ(fault(x), int(Fault::Record));
}
