// Whether two inputs were made from the same scene (and frame): every photon, GMM and tree
// file records `scene`, `scene_crc32` and `frame` (formats/README.md §Metadata), so a GMM of
// one scene rendered in another, or photons fitted from another scene's initial guess, are
// refused instead of giving a plausible wrong picture.
#pragma once
#include <cstdint>
#include <string>

#include "io/metadata.h"

namespace vp {

struct Origin {
    std::string name;  // the file, for messages
    const Metadata *meta;
};

// Fails (exit 1) naming both files and the key when their scene_crc32 differ (the scene's
// text, so one scene under two paths matches) or, with frame, their frame; keys either file
// lacks are not compared. force: a warning instead.
void check_same_origin(const Origin &a, const Origin &b, bool frame, bool force);

// The origin keys of a scene file given on the command line at this frame, from the CRC-32 of
// its bytes as the scene reader computed it (Scene::file_crc32), so the file is read once.
Metadata scene_origin(const std::string &scene_path, double frame, uint32_t scene_crc32);

}  // namespace vp
