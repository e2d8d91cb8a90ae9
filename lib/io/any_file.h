// One dispatch on file kinds for the tools that take more than one kind of vpgmm file
// (gmm-render, gmm-splat, gmm-info): the kind from the magic bytes, never from the name, and
// one wording for a file of the wrong kind or of none.
#pragma once
#include <initializer_list>

#include "io/beam_file.h"
#include "io/gmm_file.h"
#include "io/gmm_tree_file.h"
#include "io/photon_file.h"

namespace vp {

// The file's kind, if it is one of `accepted`; otherwise a FormatError naming the file, its
// kind and what was expected, in the words of the readers' own check. A file of no known kind gets the header reader's precise message
// (empty input, damaged magic, foreign file).
FileKind open_any(InputStream &in, std::initializer_list<FileKind> accepted);

// The whole file, read by its kind's reader: exactly one of photons, gmm, tree, beams is filled.
struct AnyFile {
    FileKind kind = FileKind::Unknown;
    PhotonSet photons;
    Gmm gmm;
    GmmTree tree;
    BeamSet beams;
    const Metadata &meta() const;
};
AnyFile read_any(InputStream &in, std::initializer_list<FileKind> accepted);

}  // namespace vp
