// Round trips, merging by cat, truncation and corruption of all three formats.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <unistd.h>

#include "io/crc32.h"
#include "io/gmm_file.h"
#include "io/gmm_tree_file.h"
#include "io/inspect.h"
#include "io/photon_file.h"
#include "util/test_draws.h"

using namespace vp;

namespace {

std::string temp_path(const std::string &name) {
    static std::string dir = [] {
        char tmpl[] = "/tmp/vpgmm-format-test.XXXXXX";
        return std::string(mkdtemp(tmpl));
    }();
    return dir + "/" + name;
}

std::string slurp(const std::string &p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

void spit(const std::string &p, const std::string &data) {
    std::ofstream f(p, std::ios::binary);
    f << data;
}

std::vector<Photon> random_photons(size_t n, uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u(-5, 5), pw(0, 3);
    std::vector<Photon> v(n);
    for (auto &p : v) {
        p.pos = {u(rng), u(rng), u(rng)};
        p.power = {pw(rng), pw(rng), pw(rng)};
        const glm::vec3 d = draw_vec3<float>([&] { return u(rng); }) + glm::vec3(0.f, 0.f, 0.01f);
        p.dir = glm::normalize(d);
        p.depth = uint16_t(rng() % 9);
        p.flags = uint16_t(rng() % 4);
    }
    return v;
}

Gaussian random_gaussian(std::mt19937_64 &rng) {
    std::uniform_real_distribution<double> u(-1, 1), pos(0.01, 1);
    Gaussian g;
    g.mean = {u(rng) * 10, u(rng) * 10, u(rng) * 10};
    dmat3 a = draw_dmat3([&] { return u(rng); });
    g.cov = Sym3::from_mat(a * glm::transpose(a)) + Sym3::identity(0.01);
    g.power = {pos(rng), pos(rng), pos(rng)};
    g.weight = pos(rng);
    g.lobe.mu = glm::normalize(draw_vec3([&] { return u(rng); }));
    g.lobe.kappa = pos(rng) * 100;
    g.lobe.alpha = pos(rng);
    g.direct_lobe = {glm::normalize(draw_vec3([&] { return u(rng); })), pos(rng) * 1e4, pos(rng)};
    g.direct = pos(rng);
    return g;
}

// Angle between two unit vectors, accurate for small angles.
double angle(const glm::dvec3 &a, const glm::dvec3 &b) {
    return 2 * std::asin(std::min(1.0, glm::length(a - b) / 2));
}

// Bytes from the rows of an xxd dump (formats/*.md worked examples).
std::string from_hex(const std::string &rows) {
    std::string out;
    std::istringstream in(rows);
    std::string tok;
    while (in >> tok) {
        if (tok.back() == ':') continue;
        if (tok.size() != 2 || !isxdigit(tok[0]) || !isxdigit(tok[1])) {
            std::getline(in, tok);  // the ASCII column
            continue;
        }
        out += char(std::stoi(tok, nullptr, 16));
    }
    return out;
}

bool same(const Photon &a, const Photon &b) {
    return a.pos == b.pos && a.power == b.power && a.dir == b.dir && a.depth == b.depth && a.flags == b.flags;
}

// Writes batches of the given sizes; returns the offsets where each batch starts, plus the end.
std::vector<size_t> write_batches(const std::string &path, const std::vector<size_t> &sizes,
                                  std::vector<Photon> &all, uint64_t &paths) {
    OutputFile out(path);
    Metadata m;
    m.set("scene", "test.json");
    set_run_command("format_test", 0, nullptr);
    m.add_provenance();
    PhotonWriter w(out, m);
    std::vector<size_t> offsets;
    size_t off = 0;
    for (size_t i = 0; i < sizes.size(); ++i) {
        auto ph = random_photons(sizes[i], 100 + i);
        all.insert(all.end(), ph.begin(), ph.end());
        paths += 1000 + i;
        offsets.push_back(off);
        w.write_batch(ph, 1000 + i);
        out.flush();
        off += encode_header({FileKind::Photons, kMajor, kMinor, 0, kFixedHeaderBytes, 0, kPhotonRecordBytes,
                              0, sizes[i], 1000 + i, m, 0})
                   .size() +
               sizes[i] * kPhotonRecordBytes + kTrailerBytes;
    }
    offsets.push_back(off);
    out.commit();
    return offsets;
}

int fault_of(const std::string &path) {
    std::string msg;
    return validate_file(path, msg);
}

}  // namespace

TEST(Crc32, KnownValues) {
    EXPECT_EQ(crc32("123456789", 9), 0xCBF43926u);  // the standard check value
    EXPECT_EQ(crc32("", 0), 0u);
    EXPECT_EQ(crc32("6789", 4, crc32("12345", 5)), 0xCBF43926u);
    EXPECT_EQ(crc32("The quick brown fox jumps over the lazy dog", 43), 0x414FA339u);
    const std::vector<unsigned char> zeros(32, 0), ones(32, 0xFF);
    EXPECT_EQ(crc32(zeros.data(), zeros.size()), 0x190A55ADu);
    EXPECT_EQ(crc32(ones.data(), ones.size()), 0xFF6CAB0Bu);
}

// The files' CRCs must not change with the implementation: compare with the bitwise
// definition (the hand-written tables this replaced) over unaligned starts and odd lengths.
TEST(Crc32, MatchesBitwiseDefinition) {
    auto bitwise = [](const unsigned char *p, size_t n, uint32_t crc) {
        uint32_t c = ~crc;
        while (n--) {
            c ^= *p++;
            for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        }
        return ~c;
    };
    std::vector<unsigned char> buf(70000);
    uint32_t x = 12345;
    for (auto &b : buf) b = (x = x * 1664525u + 1013904223u) >> 24;
    for (size_t start : {0u, 1u, 3u})
        for (size_t n : {0u, 1u, 7u, 4096u, 65537u})
            EXPECT_EQ(crc32(buf.data() + start, n, 0x1234u), bitwise(buf.data() + start, n, 0x1234u))
                << start << " " << n;
}

TEST(Metadata, RoundTripAndStrictParse) {
    Metadata m;
    m.set("scene", "a b=c");
    m.add("pg", "tool\t0.1\tcmd 'x'");
    m.add("pg", "tool2\t0.1\tcmd2");
    Metadata back = Metadata::parse(m.serialize(), "t");
    EXPECT_EQ(back.entries(), m.entries());
    EXPECT_EQ(back.get_all("pg").size(), 2u);
    EXPECT_THROW(Metadata::parse("noequals\n", "t"), Error);
    EXPECT_THROW(Metadata::parse("Upper=1\n", "t"), Error);
    EXPECT_THROW(Metadata::parse("k=1", "t"), Error);  // unterminated
    // formats/README.md: metadata is UTF-8.
    EXPECT_THROW(Metadata::parse("k=\xff\xfe\n", "t"), Error);
    EXPECT_THROW(Metadata::parse("k=\xc0\xaf\n", "t"), Error);          // overlong '/'
    EXPECT_THROW(Metadata::parse("k=\xed\xa0\x80\n", "t"), Error);      // a surrogate
    EXPECT_THROW(Metadata::parse("k=\xf4\x90\x80\x80\n", "t"), Error);  // above U+10FFFF
    EXPECT_THROW(Metadata::parse("k=\xe2\x82\n", "t"), Error);          // cut short
    EXPECT_EQ(Metadata::parse("k=\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80\n", "t").get("k"),
              std::string("\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80"));
    // A writer turns bytes that are not UTF-8 (a Latin-1 file name) into U+FFFD.
    Metadata w;
    w.set("scene", "caf\xe9.json");
    EXPECT_EQ(*w.get("scene"), "caf\xef\xbf\xbd.json");
    EXPECT_NO_THROW(Metadata::parse(w.serialize(), "t"));
    EXPECT_THROW(m.add("bad key", "v"), Error);
}

TEST(Metadata, CommandLineQuoting) {
    const char *argv[] = {"gmm-fit", "in put", "it's", "-k", "4096"};
    EXPECT_EQ(quote_command_line(5, argv), "gmm-fit 'in put' 'it'\\''s' -k 4096");
}

TEST(PhotonFile, RoundTripManyBatches) {
    std::vector<Photon> all;
    uint64_t paths = 0;
    std::string p = temp_path("rt.photons");
    write_batches(p, {10, 0, 70000, 3}, all, paths);
    PhotonSet s = read_photons(p);
    EXPECT_EQ(s.batches, 4u);
    EXPECT_EQ(s.paths, paths);
    ASSERT_EQ(s.photons.size(), all.size());
    for (size_t i = 0; i < all.size(); ++i) ASSERT_TRUE(same(s.photons[i], all[i])) << i;
    EXPECT_EQ(s.meta.get("scene").value_or(""), "test.json");
}

TEST(PhotonFile, CatOfTwoFilesIsOneFileWithSummedPaths) {
    std::vector<Photon> a, b;
    uint64_t pa = 0, pb = 0;
    write_batches(temp_path("a.photons"), {5, 6}, a, pa);
    write_batches(temp_path("b.photons"), {7}, b, pb);
    spit(temp_path("ab.photons"), slurp(temp_path("a.photons")) + slurp(temp_path("b.photons")));
    PhotonSet s = read_photons(temp_path("ab.photons"));
    EXPECT_EQ(s.batches, 3u);
    EXPECT_EQ(s.paths, pa + pb);
    ASSERT_EQ(s.photons.size(), a.size() + b.size());
    for (size_t i = 0; i < b.size(); ++i) EXPECT_TRUE(same(s.photons[a.size() + i], b[i]));
}

TEST(PhotonFile, TruncationAtEveryBatchBoundaryIsDetected) {
    std::vector<Photon> all;
    uint64_t paths = 0;
    std::string p = temp_path("trunc.photons");
    auto offsets = write_batches(p, {4, 9, 2}, all, paths);
    std::string data = slurp(p);
    ASSERT_EQ(offsets.back(), data.size());
    // Cutting exactly at a boundary leaves a valid, shorter file (that is what cat relies on):
    // the reader must then report fewer batches. Cutting anywhere else must be a fault.
    for (size_t cut = 0; cut < data.size(); ++cut) {
        std::string q = temp_path("cut.photons");
        spit(q, data.substr(0, cut));
        bool boundary = std::find(offsets.begin(), offsets.end(), cut) != offsets.end();
        int f = fault_of(q);
        if (boundary && cut > 0) {
            EXPECT_EQ(f, 0) << "cut at boundary " << cut;
            size_t nb = size_t(std::find(offsets.begin(), offsets.end(), cut) - offsets.begin());
            EXPECT_EQ(read_photons(q).batches, nb);
        } else {
            EXPECT_EQ(f, int(Fault::Truncated)) << "cut at " << cut;
        }
    }
}

TEST(PhotonFile, EveryBitFlipIsDetected) {
    std::vector<Photon> all;
    uint64_t paths = 0;
    std::string p = temp_path("flip.photons");
    write_batches(p, {3, 2}, all, paths);
    std::string data = slurp(p);
    std::mt19937_64 rng(7);
    // Every byte once, a random bit in it.
    for (size_t i = 0; i < data.size(); ++i) {
        std::string d = data;
        d[i] = char(d[i] ^ (1 << (rng() % 8)));
        std::string q = temp_path("flipped.photons");
        spit(q, d);
        int f = fault_of(q);
        EXPECT_NE(f, 0) << "flip at byte " << i << " went unnoticed";
        EXPECT_NE(f, int(Fault::Record)) << "flip at byte " << i << " read as a bad value, not corruption";
    }
}

TEST(PhotonFile, RejectsBadValuesEvenWithValidChecksums) {
    std::string p = temp_path("nan.photons");
    auto ph = random_photons(3, 1);
    ph[1].power.y = NAN;
    {
        OutputFile out(p);
        PhotonWriter w(out, Metadata());
        w.write_batch(ph, 3);
        out.commit();
    }
    EXPECT_EQ(fault_of(p), int(Fault::Record));
    ph[1].power.y = -1;
    {
        OutputFile out(p);
        PhotonWriter w(out, Metadata());
        w.write_batch(ph, 3);
        out.commit();
    }
    EXPECT_EQ(fault_of(p), int(Fault::Record));
}

// Flux is power / (paths summed over batches): the reader every tool uses refuses a sum that
// wraps around and a batch of photons from no path, even when other batches count paths.
TEST(PhotonFile, ImpossiblePathCountsAreFormatErrors) {
    auto write = [](const std::string &p, uint64_t paths_a, uint64_t paths_b) {
        OutputFile out(p);
        PhotonWriter w(out, Metadata());
        w.write_batch(random_photons(3, 1), paths_a);
        w.write_batch(random_photons(2, 2), paths_b);
        out.commit();
    };
    std::string p = temp_path("paths.photons");
    write(p, UINT64_MAX, 2);
    EXPECT_THROW(read_photons(p), FormatError);
    EXPECT_EQ(fault_of(p), int(Fault::Header));
    write(p, 5, 0);
    EXPECT_THROW(read_photons(p), FormatError);
    EXPECT_EQ(fault_of(p), int(Fault::Header));
    {
        InputStream in(p);
        PhotonReader r(in);
        PhotonBatch b;
        EXPECT_TRUE(r.next(b));
        EXPECT_THROW(r.next(b), FormatError);
    }
    write(p, UINT64_MAX - 2, 2);  // the largest sum is fine
    EXPECT_EQ(read_photons(p).paths, UINT64_MAX);
    // A batch of no photons may count paths, or none.
    {
        OutputFile out(p);
        PhotonWriter w(out, Metadata());
        w.write_batch(random_photons(3, 1), 4);
        w.write_batch(std::vector<Photon>(), 0);
        w.write_batch(std::vector<Photon>(), 7);
        out.commit();
    }
    EXPECT_EQ(read_photons(p).paths, 11u);
}

TEST(PhotonFile, ClaimedCountLargerThanFileIsTruncatedBeforeAllocating) {
    std::string p = temp_path("huge.photons");
    UnitHeader h;
    h.kind = FileKind::Photons;
    h.record_bytes = kPhotonRecordBytes;
    h.record_count = uint64_t(1) << 60;
    h.aux = 1;
    auto bytes = encode_header(h);
    spit(p, std::string(bytes.begin(), bytes.end()));
    EXPECT_EQ(fault_of(p), int(Fault::Truncated));
}

TEST(PhotonFile, WrongKindAndVersion) {
    std::string p = temp_path("k.gmm");
    Gmm g;
    std::mt19937_64 rng(3);
    g.components.push_back(random_gaussian(rng));
    write_gmm(p, g);
    EXPECT_THROW(read_photons(p), FormatError);
    std::string d = slurp(p);
    d[8] = 2;  // major version 2
    spit(p, d);
    EXPECT_EQ(fault_of(p), int(Fault::Version));
    spit(p, "hello world, this is text and not a vpgmm file at all");
    EXPECT_EQ(fault_of(p), int(Fault::Magic));
    spit(p, "");
    EXPECT_EQ(fault_of(p), int(Fault::Truncated));
    EXPECT_EQ(fault_of(temp_path("does-not-exist")), int(Fault::Io));
}

TEST(GmmFile, RoundTripIsExactInFloat32AndSmall) {
    std::mt19937_64 rng(11);
    Gmm g;
    g.meta.set("photons_fitted", "1000000");
    for (int i = 0; i < 4096; ++i) g.components.push_back(random_gaussian(rng));
    std::string p = temp_path("m.gmm");
    write_gmm(p, g);
    Gmm back = read_gmm(p);
    ASSERT_EQ(back.components.size(), g.components.size());
    for (size_t i = 0; i < g.components.size(); ++i) {
        const auto &a = g.components[i], &b = back.components[i];
        for (int c = 0; c < 3; ++c) {
            EXPECT_EQ(float(a.mean[c]), float(b.mean[c]));
            EXPECT_EQ(float(a.power[c]), float(b.power[c]));
        }
        for (int c = 0; c < 6; ++c) EXPECT_EQ(float(a.cov.data()[c]), float(b.cov.data()[c]));
        EXPECT_EQ(float(a.weight), float(b.weight));
        EXPECT_EQ(float(a.lobe.kappa), b.lobe.kappa);
        EXPECT_LT(angle(a.lobe.mu, b.lobe.mu), 1e-4) << i;
        EXPECT_NEAR(a.lobe.alpha, b.lobe.alpha, 1e-5) << i;
        EXPECT_EQ(float(a.direct_lobe.kappa), b.direct_lobe.kappa);
        EXPECT_LT(angle(a.direct_lobe.mu, b.direct_lobe.mu), 1e-4) << i;
        EXPECT_NEAR(a.direct_lobe.alpha, b.direct_lobe.alpha, 1e-5) << i;
        EXPECT_NEAR(a.direct, b.direct, 1e-5) << i;
    }
    EXPECT_EQ(back.meta.get("photons_fitted").value_or(""), "1000000");
    // 74 bytes a component since the lobes (1.1); the paper's 240 KB carried no directions.
    EXPECT_LE(slurp(p).size(), 300u * 1024u) << "4096 components must fit in 300 KB";
}

TEST(GmmFile, LobeDirectionsSurviveEveryOctant) {
    // The octahedral fold of the lower hemisphere, its seams and the poles.
    Gmm g;
    std::vector<glm::dvec3> dirs;
    for (int x = -1; x <= 1; ++x)
        for (int y = -1; y <= 1; ++y)
            for (int z = -1; z <= 1; ++z)
                if (x || y || z) dirs.push_back(glm::normalize(glm::dvec3(x, y, z)));
    dirs.push_back(glm::normalize(glm::dvec3(0.3, -0.2, -0.9)));
    for (const auto &d : dirs) {
        Gaussian c;
        c.weight = 1;
        c.cov = Sym3::identity();
        c.lobe = {d, 5, 0.5};
        g.components.push_back(c);
    }
    write_gmm(temp_path("dirs.gmm"), g);
    Gmm back = read_gmm(temp_path("dirs.gmm"));
    for (size_t i = 0; i < dirs.size(); ++i) EXPECT_LT(angle(back.components[i].lobe.mu, dirs[i]), 1e-4) << i;
}

TEST(GmmFile, Version10FilesReadAsIsotropicLobes) {
    // The worked examples of formats/gmm.md and gmm-tree.md before version 1.1.
    spit(temp_path("v10.gmm"), from_hex(R"(
00000000: 89 56 47 4d 0d 0a 1a 0a 01 00 00 00 40 00 00 00  .VGM........@...
00000010: 30 00 00 00 08 00 00 00 34 00 00 00 00 00 00 00  0.......4.......
00000020: 01 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00  ................
00000030: 75 6e 69 74 73 3d 6d 0a 00 00 00 00 5f bd 12 44  units=m....._..D
00000040: 00 00 00 3f 00 00 80 3e 00 00 00 3e 00 00 80 3f  ...?...>...>...?
00000050: 00 00 00 40 00 00 40 40 00 00 80 3e 00 00 00 00  ...@..@@...>....
00000060: 00 00 00 00 00 00 80 3f 00 00 00 3f 00 00 80 3f  .......?...?...?
00000070: 00 00 80 3f 70 4a 24 e1 56 45 4e 44              ...?pJ$.VEND
)"));
    Gmm g = read_gmm(temp_path("v10.gmm"));
    ASSERT_EQ(g.components.size(), 1u);
    EXPECT_EQ(g.components[0].mean, glm::dvec3(1, 2, 3));
    EXPECT_EQ(g.components[0].lobe.kappa, 0.0);
    spit(temp_path("v10.gtree"), from_hex(R"(
00000000: 89 56 47 54 0d 0a 1a 0a 01 00 00 00 40 00 00 00  .VGT........@...
00000010: 30 00 00 00 08 00 00 00 58 00 00 00 00 00 00 00  0.......X.......
00000020: 01 00 00 00 00 00 00 00 01 00 00 00 00 00 00 00  ................
00000030: 75 6e 69 74 73 3d 6d 0a 00 00 00 00 ee 49 b1 cf  units=m......I..
00000040: 00 00 00 3f 00 00 80 3e 00 00 00 3e 00 00 80 3f  ...?...>...>...?
00000050: 00 00 00 40 00 00 40 40 00 00 80 3e 00 00 00 00  ...@..@@...>....
00000060: 00 00 00 00 00 00 80 3f 00 00 00 3f 00 00 80 3f  .......?...?...?
00000070: 00 00 80 3f 00 00 80 bf 00 00 00 c0 00 00 80 bf  ...?............
00000080: 00 00 40 40 00 00 c0 40 00 00 e0 40 ff ff ff ff  ..@@...@...@....
00000090: ff ff ff ff ff ff ff ff 31 bf 26 5d 56 45 4e 44  ........1.&]VEND
)"));
    GmmTree t = read_gmm_tree(temp_path("v10.gtree"));
    ASSERT_EQ(t.nodes.size(), 1u);
    EXPECT_EQ(t.nodes[0].box_max, glm::vec3(3, 6, 7));
    EXPECT_EQ(t.nodes[0].g.lobe.kappa, 0.0);
}

TEST(GmmFile, LaterMinorVersionsFieldsAreSkippedAndBadLobesRejected) {
    std::mt19937_64 rng(3);
    Gmm g;
    for (int i = 0; i < 3; ++i) g.components.push_back(random_gaussian(rng));
    // The same records with 12 bytes of a later minor version's fields after the lobe.
    UnitHeader h;
    h.kind = FileKind::Gmm;
    h.minor = 7;
    h.record_bytes = kGaussianRecordBytes + 12;
    h.record_count = 3;
    std::string recs;
    for (size_t i = 0; i < 3; ++i) {
        unsigned char r[kGaussianRecordBytes + 12] = {};
        encode_gaussian(g.components[i], r, i);
        encode_lobes(g.components[i], r + kGaussianBytes, i);
        std::memset(r + kGaussianRecordBytes, 0xAB, 12);
        recs.append(reinterpret_cast<char *>(r), sizeof r);
    }
    auto unit = [&](const std::string &records) {
        std::vector<unsigned char> hdr = encode_header(h);
        std::string out(hdr.begin(), hdr.end());
        out += records;
        uint32_t crc = crc32(reinterpret_cast<const unsigned char *>(records.data()), records.size());
        for (int b = 0; b < 4; ++b) out += char(crc >> (8 * b));
        return out + "VEND";
    };
    spit(temp_path("v17.gmm"), unit(recs));
    Gmm back = read_gmm(temp_path("v17.gmm"));
    ASSERT_EQ(back.components.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
        EXPECT_EQ(float(back.components[i].lobe.kappa), float(g.components[i].lobe.kappa));
        EXPECT_LT(angle(back.components[i].lobe.mu, g.components[i].lobe.mu), 1e-4);
    }
    // A negative or NaN concentration with a valid checksum is a record fault.
    for (float bad : {-1.f, NAN, INFINITY}) {
        std::string r = recs;
        unsigned char k[4];
        std::memcpy(k, &bad, 4);
        r.replace(size_t(h.record_bytes) + kGaussianBytes + 2, 4, reinterpret_cast<char *>(k), 4);
        spit(temp_path("bad-lobe.gmm"), unit(r));
        EXPECT_EQ(fault_of(temp_path("bad-lobe.gmm")), int(Fault::Record)) << bad;
    }
    Gmm w;
    w.components.push_back(g.components[0]);
    w.components[0].lobe.kappa = -2;
    EXPECT_THROW(write_gmm(temp_path("bad-w.gmm"), w), Error);
    w.components[0].lobe = {glm::dvec3(1, 0, 0), 2, 1.5};
    EXPECT_THROW(write_gmm(temp_path("bad-w.gmm"), w), Error);
    w.components[0].lobe = Lobe();
    w.components[0].direct = -0.1;
    EXPECT_THROW(write_gmm(temp_path("bad-w.gmm"), w), Error);
}

TEST(GmmFile, WriterRefusesWhatTheReaderWouldReject) {
    Gmm g;
    Gaussian bad;
    bad.cov = {1, 2, 0, 1, 0, 1};  // indefinite
    g.components.push_back(bad);
    EXPECT_THROW(write_gmm(temp_path("bad.gmm"), g), Error);
    EXPECT_NE(access(temp_path("bad.gmm").c_str(), F_OK), 0) << "no partial output on failure";
}

TEST(GmmFile, BitFlipsAndTruncationDetected) {
    std::mt19937_64 rng(5);
    Gmm g;
    for (int i = 0; i < 4; ++i) g.components.push_back(random_gaussian(rng));
    std::string p = temp_path("f.gmm");
    write_gmm(p, g);
    std::string data = slurp(p);
    for (size_t i = 0; i < data.size(); ++i) {
        std::string d = data;
        d[i] = char(d[i] ^ (1 << (i % 8)));
        spit(temp_path("g.gmm"), d);
        EXPECT_NE(fault_of(temp_path("g.gmm")), 0) << i;
        spit(temp_path("g.gmm"), data.substr(0, i));
        EXPECT_EQ(fault_of(temp_path("g.gmm")), int(Fault::Truncated)) << i;
    }
    spit(temp_path("g.gmm"), data + "x");
    EXPECT_EQ(fault_of(temp_path("g.gmm")), int(Fault::Header)) << "trailing garbage";
}

namespace {
GmmTree small_tree(std::mt19937_64 &rng) {
    GmmTree t;
    t.leaf_count = 3;
    for (int i = 0; i < 3; ++i) {
        TreeNode n;
        n.g = random_gaussian(rng);
        n.box_min = glm::vec3(n.g.mean) - 1.f;
        n.box_max = glm::vec3(n.g.mean) + 1.f;
        t.nodes.push_back(n);
    }
    auto join = [&](uint32_t a, uint32_t b) {
        TreeNode n;
        n.g = t.nodes[a].g;
        n.left = a;
        n.right = b;
        n.box_min = glm::min(t.nodes[a].box_min, t.nodes[b].box_min);
        n.box_max = glm::max(t.nodes[a].box_max, t.nodes[b].box_max);
        t.nodes[a].parent = t.nodes[b].parent = uint32_t(t.nodes.size());
        t.nodes.push_back(n);
        return uint32_t(t.nodes.size() - 1);
    };
    join(join(0, 2), 1);
    return t;
}
}  // namespace

TEST(GmmTreeFile, RoundTripAndStructureChecks) {
    std::mt19937_64 rng(9);
    GmmTree t = small_tree(rng);
    std::string p = temp_path("t.gtree");
    write_gmm_tree(p, t);
    GmmTree back = read_gmm_tree(p);
    ASSERT_EQ(back.nodes.size(), 5u);
    EXPECT_EQ(back.leaf_count, 3u);
    for (size_t i = 0; i < 5; ++i) {
        EXPECT_EQ(back.nodes[i].left, t.nodes[i].left);
        EXPECT_EQ(back.nodes[i].parent, t.nodes[i].parent);
        EXPECT_EQ(back.nodes[i].box_max, t.nodes[i].box_max);
        EXPECT_EQ(float(back.nodes[i].g.lobe.kappa), float(t.nodes[i].g.lobe.kappa));
        EXPECT_LT(angle(back.nodes[i].g.lobe.mu, t.nodes[i].g.lobe.mu), 1e-4);
    }
    GmmTree bad = t;
    bad.nodes[4].left = 4;  // self link
    EXPECT_THROW(write_gmm_tree(temp_path("bad.gtree"), bad), FormatError);
    bad = t;
    bad.nodes[3].box_max.x -= 0.5f;  // no longer contains child 0 or 2
    EXPECT_THROW(write_gmm_tree(temp_path("bad.gtree"), bad), FormatError);
    bad = t;
    bad.nodes[0].parent = 4;
    EXPECT_THROW(write_gmm_tree(temp_path("bad.gtree"), bad), FormatError);
    bad = t;
    bad.leaf_count = 2;
    EXPECT_THROW(write_gmm_tree(temp_path("bad.gtree"), bad), FormatError);
}

TEST(Stream, OutputIsAtomic) {
    std::string p = temp_path("atomic.bin");
    spit(p, "old");
    {
        OutputFile out(p);
        out.write("new data", 8);
        // destroyed without commit: the old file stays, no temporary is left behind
    }
    EXPECT_EQ(slurp(p), "old");
    {
        OutputFile out(p);
        out.write("new data", 8);
        out.commit();
    }
    EXPECT_EQ(slurp(p), "new data");
    std::string dir = p.substr(0, p.rfind('/'));
    std::string cmd = "ls -a " + dir + " | grep -c tmp";
    FILE *f = popen(cmd.c_str(), "r");
    int n = -1;
    ASSERT_EQ(fscanf(f, "%d", &n), 1);
    pclose(f);
    EXPECT_EQ(n, 0);
}

// One provenance rule for every tool: the inputs' chains (a line shared by two inputs once),
// then this run's line, recorded by the tool runner.
TEST(Metadata, ProvenanceChainsInputsThenThisRun) {
    const char *argv[] = {"gmm-fit", "in put.photons", "-o", "x.gmm"};
    set_run_command("gmm-fit", 4, argv);
    Metadata shot, init, out;
    shot.add("pg", "photon-shoot\t0\tphoton-shoot s.json");
    init.add("pg", "photon-shoot\t0\tphoton-shoot s.json");
    init.add("pg", "gmm-init\t0\tgmm-init p");
    out.append_provenance_of(init);
    out.append_provenance_of(shot);
    out.add_provenance();
    const auto pg = out.get_all("pg");
    ASSERT_EQ(pg.size(), 3u);
    EXPECT_EQ(pg[0], "photon-shoot\t0\tphoton-shoot s.json");
    EXPECT_EQ(pg[1], "gmm-init\t0\tgmm-init p");
    EXPECT_EQ(pg[2], std::string("gmm-fit\t") + kVersion + "\tgmm-fit 'in put.photons' -o x.gmm");
    EXPECT_EQ(out.joined("pg"), pg[0] + "\n" + pg[1] + "\n" + pg[2]);
    EXPECT_EQ(run_tool_name(), "gmm-fit");
}

// Image headers may carry attribute names that are no vpgmm key: readable, never written
// into a vpgmm file.
TEST(Metadata, ForeignKeysAreReadOnly) {
    Metadata m;
    m.add_foreign("capDate", "2026:12:17");
    EXPECT_EQ(*m.get("capDate"), "2026:12:17");
    EXPECT_THROW(m.serialize(), Error);
    EXPECT_THROW(m.add("capDate", "x"), Error);
}
