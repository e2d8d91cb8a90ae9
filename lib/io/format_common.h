// What the three vpgmm binary formats share (formats/README.md): the PNG-style magic, the
// 48-byte fixed header with version, sizes and counts, key=value metadata, a header CRC, the
// record payload and an 8-byte trailer with the payload CRC. A photon file is a sequence of
// such units ("batches"); a GMM or GMM-tree file is exactly one.
#pragma once
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "util/error.h"
#include "io/metadata.h"
#include "io/stream.h"

namespace vp {

enum class FileKind { Unknown = 0, Photons, Gmm, GmmTree, Beams };
const char *kind_name(FileKind k);

// Fault kinds; gmm-info --validate exits with these numbers (formats/README.md §Exit codes).
enum class Fault {
    Io = 1,         // cannot open or read
    Magic = 3,      // not a vpgmm file, or the wrong kind
    Version = 4,    // unsupported major version
    Header = 5,     // impossible sizes, bad metadata, header CRC mismatch
    Truncated = 6,  // the file ends inside a header, payload or trailer
    Checksum = 7,   // payload CRC mismatch
    Record = 8,     // a record holds an invalid value (NaN, negative power, non-SPD covariance...)
};
const char *fault_name(Fault f);

struct FormatError : Error {
    Fault fault;
    FormatError(Fault f, const std::string &msg) : Error(msg), fault(f) {}
};

constexpr uint16_t kMajor = 1;
constexpr uint16_t kMinor = 0;
constexpr uint32_t kFixedHeaderBytes = 48;
constexpr uint32_t kMaxHeaderBytes = 1u << 20;
constexpr uint32_t kMaxRecordBytes = 4096;
constexpr uint32_t kTrailerBytes = 8;
extern const unsigned char kTrailerTag[4];  // "VEND"

const unsigned char *magic_of(FileKind k);
// Looks at the first 8 bytes without consuming them. Unknown if too short or unrecognised.
FileKind detect_kind(InputStream &in);

struct UnitHeader {
    FileKind kind = FileKind::Unknown;
    uint16_t major = kMajor, minor = kMinor;
    uint32_t header_bytes = 0, meta_offset = kFixedHeaderBytes, meta_bytes = 0;
    uint32_t record_bytes = 0, flags = 0;
    uint64_t record_count = 0;
    uint64_t aux = 0;  // photons, beams: emitted paths; tree: leaf count; GMM: 0
    Metadata meta;
    uint64_t file_offset = 0;  // where this unit starts in its stream
};

// Encoded header bytes (length header_bytes), CRC included.
std::vector<unsigned char> encode_header(const UnitHeader &h);

// Reads and checks one unit header. `what` prefixes messages ("file.vph: batch 3"). Checks
// the magic against `expected`, the major version, sizes (record_bytes >= min_record_bytes,
// payload against the remaining file length when known) and the header CRC.
UnitHeader read_unit_header(InputStream &in, FileKind expected, uint32_t min_record_bytes,
                            const std::string &what);

// Reads the payload of a unit in bounded chunks (memory follows the data actually present,
// never the claimed count), checks the trailer and its CRC, and calls `decode` for each
// record with its bytes. decode throws FormatError(Fault::Record) for bad values.
template <class Decode>
void read_unit_records(InputStream &in, const UnitHeader &h, const std::string &what, Decode &&decode);

// Writes payload bytes and the trailer for one unit.
void write_unit(OutputFile &out, const UnitHeader &h, const unsigned char *records,
                size_t record_bytes_total);

// Helpers shared by record decoders.
bool all_finite(const float *v, int n);

// ---- implementation of the template ---------------------------------------------------
void read_unit_chunk(InputStream &in, const UnitHeader &h, const std::string &what,
                     std::vector<unsigned char> &buf, uint64_t first, uint64_t n, uint32_t &crc);
void read_unit_trailer(InputStream &in, const UnitHeader &h, const std::string &what, uint32_t crc);

template <class Decode>
void read_unit_records(InputStream &in, const UnitHeader &h, const std::string &what, Decode &&decode) {
    // Chunks of at most 4 MiB: memory follows the bytes present, not the count claimed.
    const uint64_t kChunk = std::max<uint64_t>(1, (4u << 20) / h.record_bytes);
    std::vector<unsigned char> buf;
    uint32_t crc = 0;
    // A corrupted record is reported as a checksum fault: decoding errors are held back
    // until the CRC has been checked.
    bool have_error = false;
    FormatError first_error(Fault::Record, "");
    for (uint64_t first = 0; first < h.record_count; first += kChunk) {
        uint64_t n = std::min<uint64_t>(kChunk, h.record_count - first);
        read_unit_chunk(in, h, what, buf, first, n, crc);
        for (uint64_t i = 0; i < n && !have_error; ++i) {
            try {
                decode(first + i, buf.data() + i * h.record_bytes);
            } catch (const FormatError &e) {
                first_error = e;
                have_error = true;
            }
        }
    }
    read_unit_trailer(in, h, what, crc);
    if (have_error) throw first_error;
}

}  // namespace vp
