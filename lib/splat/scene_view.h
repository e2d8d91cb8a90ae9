// What gmm-splat takes from a scene file (formats/scene.md): the camera, and the default
// medium the camera looks through (its extinction, everywhere or inside its box region).
// Splatting draws the GMM only: surfaces, and the media inside closed shapes, are not drawn.
#pragma once
#include <string>

#include "scene/scene.h"
#include "splat/math.h"

namespace vp {

SplatMedium splat_medium_of(const Scene &scene);
// A one-line note on what of the scene the splats ignore ("" if nothing): shapes, and media
// other than the default one.
std::string splat_scene_caveat(const Scene &scene);

}  // namespace vp
