#include "io/any_file.h"

#include <algorithm>
#include <string>

namespace vp {

FileKind open_any(InputStream &in, std::initializer_list<FileKind> accepted) {
    const FileKind k = detect_kind(in);
    if (k == FileKind::Unknown) read_unit_header(in, FileKind::Photons, kPhotonRecordBytes, in.name());
    if (std::find(accepted.begin(), accepted.end(), k) != accepted.end()) return k;
    std::string expected;
    size_t i = 0;
    for (FileKind a : accepted) {
        if (i++) expected += i == accepted.size() ? " or " : ", ";
        expected += kind_name(a);
    }
    throw FormatError(Fault::Magic, in.name() + ": is a " + kind_name(k) + " file, expected " + expected);
}

const Metadata &AnyFile::meta() const {
    switch (kind) {
    case FileKind::Photons: return photons.meta;
    case FileKind::Gmm: return gmm.meta;
    case FileKind::Beams: return beams.meta;
    default: return tree.meta;
    }
}

AnyFile read_any(InputStream &in, std::initializer_list<FileKind> accepted) {
    AnyFile f;
    f.kind = open_any(in, accepted);
    switch (f.kind) {
    case FileKind::Photons: f.photons = read_photons(in); break;
    case FileKind::Gmm: f.gmm = read_gmm(in); break;
    case FileKind::Beams: f.beams = read_beams(in); break;
    default: f.tree = read_gmm_tree(in); break;
    }
    return f;
}

}  // namespace vp
