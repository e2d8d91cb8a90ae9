#include "io/path_batches.h"

namespace vp {

UnitHeader PathBatchReader::read_checked_header(const std::string &what) {
    UnitHeader h = read_unit_header(in_, kind_, record_bytes_, what);
    if (h.record_count > 0 && h.aux == 0)
        throw FormatError(Fault::Header, what + ": " + noun_ + " stored but 0 emitted paths");
    if (h.aux > UINT64_MAX - paths_)
        throw FormatError(Fault::Header, what + ": emitted paths summed over the batches overflow 2^64");
    return h;
}

}  // namespace vp
