// The scene: camera, shapes, materials, media and lights, loaded from a JSON scene file
// (formats/scene.md) and evaluated at one animation frame. Everything is in world space and
// fully resolved: names are indices, transforms and keyframes applied, meshes loaded.
//
//   vp::Scene scene = vp::load_scene("scene.json", frame);
//   vp::Accel accel(scene);              // lib/accel.h: Embree ray queries
//   const vp::Camera &cam = scene.require_camera();
//
// Loading errors throw vp::Error with "FILE: JSON-PATH: problem", the JSON path written as
// a JSON Pointer (RFC 6901), e.g. "scene.json: /shapes/2/radius: must be > 0 (got -1)".
// Unknown keys are errors.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "scene/camera.h"
#include "scene/lights.h"
#include "scene/materials.h"
#include "scene/medium.h"
#include "scene/shapes.h"

namespace vp {

// Numeric limits of scenes (formats/scene.md), checked by the parser so that no value reaches
// Embree (which works in float and asserts on ray origins beyond ~1.8e18) or the estimators
// where it would overflow to inf or NaN. Coordinates are those of every point of geometry,
// lights, camera and default region after transforms and keyframe interpolation.
constexpr double kMaxSceneCoordinate = 1e9;    // |x|, |y|, |z| in scene units
constexpr double kMaxLightPower = 1e20;        // W per channel
constexpr double kMaxLightRadiance = 1e30;     // area lights: power / (pi area) per channel
constexpr double kMinSpotConeAngle = 0.01;     // degrees
constexpr double kMaxMediumCoefficient = 1e9;  // sigma_s, sigma_a per channel, 1/scene unit

struct Scene {
    std::string path;         // the scene file as given ("" when parsed from a string)
    double frame = 0;         // the animation frame this scene was evaluated at
    std::string units = "m";  // length unit of positions and 1/sigma (recorded in outputs)
    uint32_t file_crc32 = 0;  // CRC-32 of the scene file's bytes (load_scene), its outputs' scene_crc32

    std::optional<Camera> camera;
    std::vector<Material> materials;
    std::vector<Medium> media;
    std::vector<Shape> shapes;  // the default medium's region, if any, is the last shape
    std::vector<Light> lights;

    int default_medium = kVacuum;  // fills space outside every shape interior...
    bool default_region = false;   // ...or only the box [region_lo, region_hi]
    glm::dvec3 region_lo{0.0}, region_hi{0.0};

    // The camera, or Error("FILE: the scene has no camera").
    const Camera &require_camera() const;
    // Bounds of all finite geometry (shapes and the default region); false if none.
    bool bounds(glm::dvec3 &lo, glm::dvec3 &hi) const;
    // Whether some medium with sigma_s > 0 in a channel fills a part of space (the default
    // medium or a shape's interior or exterior).
    bool has_scattering_medium() const;
    // Whether some medium has an anisotropic (HG, g != 0) phase function.
    bool anisotropic() const;
    int find_medium(const std::string &name) const;    // -1 if absent
    int find_material(const std::string &name) const;  // -1 if absent
    // "name" of a medium index ("vacuum" for kVacuum).
    std::string medium_name(int m) const;
};

// Reads, validates and evaluates a scene file at `frame`. Mesh paths in the file are
// relative to the scene file's folder.
Scene load_scene(const std::string &path, double frame = 0);
// The same from JSON text; `name` is used in messages, `base_dir` resolves mesh paths.
Scene parse_scene(const std::string &json_text, const std::string &name, const std::string &base_dir,
                  double frame = 0);

}  // namespace vp
