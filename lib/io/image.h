// RGB float images and their files: linear EXR through OpenEXR (with string metadata), and
// tone-mapped 8-bit PNG through stb_image_write. OpenImageIO is deliberately not used here:
// linking it costs ~0.4 s per process start (docs/building.md §5.2).
#pragma once
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "io/metadata.h"

namespace vp {

struct Image {
    int width = 0, height = 0;
    std::vector<float> rgb;  // row-major from the top row, 3 floats a pixel
    Image() = default;
    Image(int w, int h) : width(w), height(h), rgb(size_t(w) * size_t(h) * 3, 0.f) {}
    float *at(int x, int y) { return &rgb[(size_t(y) * size_t(width) + size_t(x)) * 3]; }
    const float *at(int x, int y) const { return &rgb[(size_t(y) * size_t(width) + size_t(x)) * 3]; }
};

// Atomic (temporary file + rename); "-" writes to stdout.
void write_exr(const std::string &path, const Image &img, const Metadata &meta = {});
Image read_exr(const std::string &path, Metadata *meta = nullptr);
// exposure in stops; sRGB transfer; values clamped to [0, 1].
void write_png(const std::string &path, const Image &img, double exposure = 0.0);
// Scale that maps the given percentile of luminance to 1 (auto exposure for previews).
double auto_exposure(const Image &img, double percentile = 0.99);
// Whether path ends in ext (lower case), ignoring case: "OUT.PNG" has ".png".
bool has_extension(const std::string &path, const std::string &ext);
// By extension: .exr writes EXR, .png writes PNG (auto exposure plus `exposure` stops).
void write_image(const std::string &path, const Image &img, const Metadata &meta = {}, double exposure = 0.0);

}  // namespace vp
