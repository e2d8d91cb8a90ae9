#include "io/format_common.h"

#include <cmath>
#include <cstring>

#include "io/binio.h"
#include "io/crc32.h"

namespace vp {

namespace {
// PNG-style: a high-bit byte (7-bit transfers), CR LF (line-ending conversion), ^Z (DOS
// type), LF (LF->CRLF). The three letters name the kind.
const unsigned char kMagic[4][8] = {
    {0x89, 'V', 'P', 'H', '\r', '\n', 0x1A, '\n'},  // photons
    {0x89, 'V', 'G', 'M', '\r', '\n', 0x1A, '\n'},  // GMM
    {0x89, 'V', 'G', 'T', '\r', '\n', 0x1A, '\n'},  // GMM tree
    {0x89, 'V', 'B', 'M', '\r', '\n', 0x1A, '\n'},  // photon beams
};

std::string hex32(uint32_t v) { return strprintf("0x%08x", v); }

// Fuzzing builds accept wrong CRCs so the fuzzer gets past them to the value and structure
// checks; never set in a build that users run.
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
constexpr bool kSkipChecksums = true;
#else
constexpr bool kSkipChecksums = false;
#endif
}  // namespace

const unsigned char kTrailerTag[4] = {'V', 'E', 'N', 'D'};

const char *kind_name(FileKind k) {
    switch (k) {
    case FileKind::Photons: return "photons";
    case FileKind::Gmm: return "gmm";
    case FileKind::GmmTree: return "gmm-tree";
    case FileKind::Beams: return "beams";
    default: return "unknown";
    }
}

const char *fault_name(Fault f) {
    switch (f) {
    case Fault::Io: return "io";
    case Fault::Magic: return "magic";
    case Fault::Version: return "version";
    case Fault::Header: return "header";
    case Fault::Truncated: return "truncated";
    case Fault::Checksum: return "checksum";
    case Fault::Record: return "record";
    }
    return "?";
}

const unsigned char *magic_of(FileKind k) {
    switch (k) {
    case FileKind::Photons: return kMagic[0];
    case FileKind::Gmm: return kMagic[1];
    case FileKind::GmmTree: return kMagic[2];
    case FileKind::Beams: return kMagic[3];
    default: return nullptr;
    }
}

FileKind detect_kind(InputStream &in) {
    unsigned char m[8];
    if (in.peek(m, 8) < 8) return FileKind::Unknown;
    for (FileKind k : {FileKind::Photons, FileKind::Gmm, FileKind::GmmTree, FileKind::Beams})
        if (std::memcmp(m, magic_of(k), 8) == 0) return k;
    return FileKind::Unknown;
}

bool all_finite(const float *v, int n) {
    for (int i = 0; i < n; ++i)
        if (!std::isfinite(v[i])) return false;
    return true;
}

std::vector<unsigned char> encode_header(const UnitHeader &h) {
    std::string meta = h.meta.serialize();
    uint64_t need = uint64_t(kFixedHeaderBytes) + meta.size() + 4;
    uint64_t hb = (need + 7) / 8 * 8;
    if (hb > kMaxHeaderBytes) fail("metadata too large (%zu bytes)", meta.size());
    std::vector<unsigned char> b(size_t(hb), 0);
    std::memcpy(b.data(), magic_of(h.kind), 8);
    le::put_u16(&b[8], kMajor);
    le::put_u16(&b[10], h.minor);
    le::put_u32(&b[12], uint32_t(hb));
    le::put_u32(&b[16], kFixedHeaderBytes);
    le::put_u32(&b[20], uint32_t(meta.size()));
    le::put_u32(&b[24], h.record_bytes);
    le::put_u32(&b[28], h.flags);
    le::put_u64(&b[32], h.record_count);
    le::put_u64(&b[40], h.aux);
    std::memcpy(&b[kFixedHeaderBytes], meta.data(), meta.size());
    le::put_u32(&b[size_t(hb) - 4], crc32(b.data(), size_t(hb) - 4));
    return b;
}

UnitHeader read_unit_header(InputStream &in, FileKind expected, uint32_t min_record_bytes,
                            const std::string &what) {
    UnitHeader h;
    h.file_offset = in.offset();
    unsigned char fixed[kFixedHeaderBytes];
    size_t got = in.read(fixed, sizeof fixed);
    if (got < 8) {
        if (got == 0) throw FormatError(Fault::Truncated, what + ": empty input, no header");
        throw FormatError(Fault::Truncated, what + ": file ends inside the magic bytes");
    }
    FileKind kind = FileKind::Unknown;
    for (FileKind k : {FileKind::Photons, FileKind::Gmm, FileKind::GmmTree, FileKind::Beams})
        if (std::memcmp(fixed, magic_of(k), 8) == 0) kind = k;
    if (kind == FileKind::Unknown) {
        // Tell apart text-mode damage from a foreign file: same letters, mangled bytes.
        bool mangled = fixed[1] == 'V' && (fixed[2] == 'P' || fixed[2] == 'G' || fixed[2] == 'B');
        throw FormatError(Fault::Magic, what + (mangled ? ": magic bytes damaged (text-mode transfer?)"
                                                        : ": not a vpgmm file (bad magic)"));
    }
    if (kind != expected)
        throw FormatError(Fault::Magic,
                          what + ": is a " + kind_name(kind) + " file, expected " + kind_name(expected));
    if (got < kFixedHeaderBytes) throw FormatError(Fault::Truncated, what + ": file ends inside the header");
    h.kind = kind;
    h.major = le::get_u16(&fixed[8]);
    h.minor = le::get_u16(&fixed[10]);
    if (h.major != kMajor)
        throw FormatError(Fault::Version,
                          what + strprintf(": format version %u.%u is not supported (this reader "
                                           "reads %u.x)",
                                           h.major, h.minor, kMajor));
    h.header_bytes = le::get_u32(&fixed[12]);
    h.meta_offset = le::get_u32(&fixed[16]);
    h.meta_bytes = le::get_u32(&fixed[20]);
    h.record_bytes = le::get_u32(&fixed[24]);
    h.flags = le::get_u32(&fixed[28]);
    h.record_count = le::get_u64(&fixed[32]);
    h.aux = le::get_u64(&fixed[40]);
    if (h.header_bytes < kFixedHeaderBytes + 4 || h.header_bytes > kMaxHeaderBytes || h.header_bytes % 8 != 0)
        throw FormatError(Fault::Header, what + strprintf(": impossible header length %u", h.header_bytes));
    if (h.meta_offset < kFixedHeaderBytes || uint64_t(h.meta_offset) + h.meta_bytes > h.header_bytes - 4)
        throw FormatError(Fault::Header, what + strprintf(": metadata (offset %u, %u bytes) lies "
                                                          "outside the %u-byte header",
                                                          h.meta_offset, h.meta_bytes, h.header_bytes));
    if (h.record_bytes < min_record_bytes || h.record_bytes > kMaxRecordBytes)
        throw FormatError(Fault::Header, what + strprintf(": record length %u is impossible "
                                                          "(at least %u, at most %u)",
                                                          h.record_bytes, min_record_bytes, kMaxRecordBytes));
    if (auto rem = in.remaining()) {
        uint64_t rest_of_header = h.header_bytes - kFixedHeaderBytes;
        if (*rem < rest_of_header)
            throw FormatError(Fault::Truncated, what + ": file ends inside the header");
        // Divide instead of multiplying: a hostile count must not overflow.
        uint64_t room = *rem - rest_of_header;
        if (room < kTrailerBytes || (room - kTrailerBytes) / h.record_bytes < h.record_count)
            throw FormatError(Fault::Truncated,
                              what + strprintf(": header promises %llu records of %u bytes but the "
                                               "file has only %llu bytes left",
                                               (unsigned long long)h.record_count, h.record_bytes,
                                               (unsigned long long)room));
    }
    std::vector<unsigned char> hdr(h.header_bytes);
    std::memcpy(hdr.data(), fixed, kFixedHeaderBytes);
    size_t rest = h.header_bytes - kFixedHeaderBytes;
    if (in.read(hdr.data() + kFixedHeaderBytes, rest) < rest)
        throw FormatError(Fault::Truncated, what + ": file ends inside the header");
    uint32_t stored = le::get_u32(&hdr[h.header_bytes - 4]);
    uint32_t computed = crc32(hdr.data(), h.header_bytes - 4);
    if (stored != computed && !kSkipChecksums)
        throw FormatError(Fault::Header, what + ": header checksum mismatch (stored " + hex32(stored) +
                                             ", computed " + hex32(computed) + ")");
    std::string text(reinterpret_cast<const char *>(&hdr[h.meta_offset]), h.meta_bytes);
    try {
        h.meta = Metadata::parse(text, what);
    } catch (const FormatError &) {
        throw;
    } catch (const Error &e) {
        throw FormatError(Fault::Header, e.what());
    }
    return h;
}

void read_unit_chunk(InputStream &in, const UnitHeader &h, const std::string &what,
                     std::vector<unsigned char> &buf, uint64_t first, uint64_t n, uint32_t &crc) {
    size_t bytes = size_t(n * h.record_bytes);
    buf.resize(bytes);
    size_t got = in.read(buf.data(), bytes);
    crc = crc32(buf.data(), got, crc);
    if (got < bytes)
        throw FormatError(Fault::Truncated,
                          what + strprintf(": file ends inside record %llu of %llu",
                                           (unsigned long long)(first + got / h.record_bytes),
                                           (unsigned long long)h.record_count));
}

void read_unit_trailer(InputStream &in, const UnitHeader &h, const std::string &what, uint32_t crc) {
    (void)h;
    unsigned char t[kTrailerBytes];
    if (in.read(t, kTrailerBytes) < kTrailerBytes)
        throw FormatError(Fault::Truncated, what + ": file ends before the end-of-unit trailer");
    if (std::memcmp(t + 4, kTrailerTag, 4) != 0)
        throw FormatError(Fault::Checksum, what + ": end-of-unit trailer damaged (no VEND tag)");
    uint32_t stored = le::get_u32(t);
    if (stored != crc && !kSkipChecksums)
        throw FormatError(Fault::Checksum, what + ": record checksum mismatch (stored " + hex32(stored) +
                                               ", computed " + hex32(crc) + ")");
}

void write_unit(OutputFile &out, const UnitHeader &h, const unsigned char *records,
                size_t record_bytes_total) {
    std::vector<unsigned char> hdr = encode_header(h);
    out.write(hdr.data(), hdr.size());
    out.write(records, record_bytes_total);
    unsigned char t[kTrailerBytes];
    le::put_u32(t, crc32(records, record_bytes_total));
    std::memcpy(t + 4, kTrailerTag, 4);
    out.write(t, kTrailerBytes);
}

}  // namespace vp
