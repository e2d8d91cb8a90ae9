// What the photons and beams formats share (formats/photons.md, formats/beams.md): a file is a
// sequence of units, one a batch, whose header's aux field counts the light paths emitted to
// produce it, so that `cat a b > c` merges runs and flux = stored power / (paths summed over
// the batches). The rules on those counts live here, once, for both record types: a batch that
// stores records but counts 0 paths, or counts that overflow 64 bits summed, are format errors,
// so no consumer can divide by a zero or wrapped count.
#pragma once
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "io/format_common.h"
#include "util/huge_pages.h"

namespace vp {

class PathBatchReader {
public:
    // noun: what the records are, for messages ("photons", "beams").
    PathBatchReader(InputStream &in, FileKind kind, uint32_t record_bytes, const char *noun)
        : in_(in), kind_(kind), record_bytes_(record_bytes), noun_(noun) {}

    // The next batch, every record checked by decode(record bytes, index, what) before this
    // returns; false at a clean end of input (after at least one batch: an empty input throws).
    template <class Record, class Decode>
    bool next(Metadata &meta, uint64_t &paths, std::vector<Record> &records, Decode &&decode) {
        if (batches_ > 0 && in_.at_eof()) return false;
        const std::string what = in_.name() + strprintf(": batch %zu", batches_ + 1);
        UnitHeader h = read_checked_header(what);
        meta = h.meta;
        paths = h.aux;
        records.clear();
        read_unit_records(in_, h, what, [&](uint64_t i, const unsigned char *rec) {
            records.push_back(decode(rec, i, what));
        });
        paths_ += h.aux;
        last_ = std::move(h);
        ++batches_;
        return true;
    }
    size_t batches() const { return batches_; }
    const UnitHeader &last_header() const { return last_; }

private:
    UnitHeader read_checked_header(const std::string &what);
    InputStream &in_;
    FileKind kind_;
    uint32_t record_bytes_;
    const char *noun_;
    size_t batches_ = 0;
    uint64_t paths_ = 0;
    UnitHeader last_;
};

// One batch: the header (meta, the paths emitted for it) and n records of record_bytes each,
// encoded by encode(record, out) into buf (reused between batches), in minor version minor.
template <class Record, class Encode>
void write_path_batch(OutputFile &out, FileKind kind, uint32_t record_bytes, const Metadata &meta,
                      const Record *records, size_t n, uint64_t paths, std::vector<unsigned char> &buf,
                      Encode &&encode, uint16_t minor = kMinor) {
    UnitHeader h;
    h.kind = kind;
    h.minor = minor;
    h.record_bytes = record_bytes;
    h.record_count = n;
    h.aux = paths;
    h.meta = meta;
    buf.resize(n * record_bytes);
    for (size_t i = 0; i < n; ++i) encode(records[i], &buf[i * record_bytes]);
    write_unit(out, h, buf.data(), buf.size());
}

// A whole file in memory through Reader (PhotonReader, BeamReader): the first batch's
// metadata, the summed paths, every batch's records in order.
template <class Set, class Batch, class Reader, class Records>
Set read_all_batches(InputStream &in, Records Set::*set_records, Records Batch::*batch_records) {
    Reader reader(in);
    Set set;
    Batch b;
    while (reader.next(b)) {
        if (set.batches == 0) set.meta = b.meta;
        set.paths += b.paths;
        Records &all = set.*set_records;
        const Records &these = b.*batch_records;
        // Doubling, as insert would, into storage advised for huge pages (util/huge_pages.h).
        if (all.size() + these.size() > all.capacity())
            reserve_huge(all, std::max(2 * all.capacity(), all.size() + these.size()));
        all.insert(all.end(), these.begin(), these.end());
        ++set.batches;
    }
    return set;
}

}  // namespace vp
