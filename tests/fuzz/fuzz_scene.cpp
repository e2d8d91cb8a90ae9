// The scene parser (lib/scene/scene.cpp) on arbitrary text, at frame 0 and between keyframes.
// Rejection with vp::Error is the expected outcome for bad input; crashes, hangs, leaks and
// undefined behaviour (an overflow in a limit check, a NaN let through) are what is looked for.
#include <cmath>
#include <cstdint>
#include <string>

#include "io/vdb_grid.h"
#include "scene/mesh_io.h"
#include "scene/scene.h"
#include "util/error.h"

// Mesh files are not opened: fuzzed paths could name any file on the machine (/dev/zero, a
// FIFO that blocks). The mesh readers are tested on their own (lib/scene/shapes_test.cpp).
vp::TriangleMesh vp::load_mesh(const std::string &path) {
    vp::fail("%s: mesh files are not read while fuzzing", path.c_str());
}

// Nor grid files (the same reason; and OpenVDB is not linked here). The reader is tested in
// lib/scene/grid_medium_test.cpp.
vp::VoxelGrid vp::read_vdb_grid(const std::string &path, const std::string &) {
    vp::fail("%s: grid files are not read while fuzzing", path.c_str());
}

namespace {
bool finite(const glm::dvec3 &v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    std::string text(reinterpret_cast<const char *>(data), size);
    // The generated meshes cost up to 4 million cells times 4096 waves: legitimate, but far
    // beyond a fuzzer's per-input timeout. Their parameters are read by the same helpers as
    // every other value, which stay fuzzed.
    if (text.find("heightfield") != std::string::npos || text.find("bumpy_sphere") != std::string::npos)
        return 0;
    for (double frame : {0.0, 7.25}) {
        try {
            vp::Scene s = vp::parse_scene(text, "fuzz.json", "", frame);
            // What the parser accepts lies within the documented limits (scene.h).
            for (const vp::Light &l : s.lights)
                if (!finite(l.position) || !(std::fabs(l.position.x) <= vp::kMaxSceneCoordinate) ||
                    !finite(l.power) || !(l.power.x <= vp::kMaxLightPower))
                    __builtin_trap();
            for (const vp::Medium &m : s.media)
                if (!(m.sigma_s.x <= vp::kMaxMediumCoefficient) ||
                    !(m.sigma_a.y <= vp::kMaxMediumCoefficient))
                    __builtin_trap();
        } catch (const vp::Error &) {
        }
    }
    return 0;
}
