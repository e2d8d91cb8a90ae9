// RGB float images and their files, the format chosen by the extension. EXR (OpenEXR), PNG
// (stb_image_write) and Radiance HDR are written directly, and EXR plus what stb_image reads
// (PNG, JPEG, BMP, TGA, GIF, HDR, PNM) read directly; every other format OpenImageIO knows
// (TIFF, JPEG output, WebP, ...) goes through the vpgmm-oiio.so plugin, loaded only then:
// linking OpenImageIO costs ~0.3 s per process start (io/oiio_plugin.h, docs/building.md §5.2).
#pragma once
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "io/metadata.h"

namespace vp {

struct Image {
    int width = 0, height = 0;  // the pixels held: the data window
    std::vector<float> rgb;     // row-major from the top row, 3 floats a pixel
    // Where the pixels lie in the full image (EXR's data window inside the display window):
    // a crop tile holds only its rectangle. full_width/height 0: the same as width/height.
    int x0 = 0, y0 = 0, full_width = 0, full_height = 0;
    Image() = default;
    Image(int w, int h) : width(w), height(h), rgb(size_t(w) * size_t(h) * 3, 0.f) {}
    float *at(int x, int y) { return &rgb[(size_t(y) * size_t(width) + size_t(x)) * 3]; }
    const float *at(int x, int y) const { return &rgb[(size_t(y) * size_t(width) + size_t(x)) * 3]; }
    int display_width() const { return full_width > 0 ? full_width : width; }
    int display_height() const { return full_height > 0 ? full_height : height; }
    bool is_window() const {
        return x0 != 0 || y0 != 0 || display_width() != width || display_height() != height;
    }
};

// The image in its full display window, zeros outside the data window.
Image to_display_window(const Image &img);
// The pixels x0 <= x < x1, y0 <= y < y1 of a full image, as a data window within it.
Image data_window(const Image &img, int x0, int y0, int x1, int y1);

// Atomic (temporary file + rename); "-" writes to stdout. Metadata keys become attributes
// "vpgmm:KEY", typed int, double or string by their value; "software" is written unprefixed
// (this tool and version unless meta sets it). An Image window is written as the data window.
void write_exr(const std::string &path, const Image &img, const Metadata &meta = {});
// Any image format (by content, "-": stdin); linear RGB (8/16-bit pixels decoded from sRGB).
// meta receives the attributes: "vpgmm:KEY" as KEY, others (e.g. "software") by their names.
Image read_image(const std::string &path, Metadata *meta = nullptr);
inline Image read_exr(const std::string &path, Metadata *meta = nullptr) { return read_image(path, meta); }
// exposure in stops; then tone_map() and the sRGB transfer. curve false: each channel clamped
// to [0, 1] instead, as gmm-splat's display shader does (its window and headless PNGs match).
void write_png(const std::string &path, const Image &img, double exposure = 0.0, bool curve = true);
// Display values in [0, 1] (linear, before the sRGB transfer) of scaled linear RGB: values up
// to a knee stay, brighter ones roll off smoothly towards 1 along their own hue (the largest
// channel is compressed and the others scaled with it), and where that leaves the luminance
// short of its own compressed value the colour is mixed with white. So a saturated channel
// neither clips alone nor shifts the hue; only very bright pixels reach white.
void tone_map(float rgb[3]);
// Scale that maps the given percentile of each pixel's largest channel to 1 (auto exposure
// for previews: at most 1 - percentile of the pixels reach the tone curve's shoulder).
double auto_exposure(const Image &img, double percentile = 0.99);
// Whether path ends in ext (lower case), ignoring case: "OUT.PNG" has ".png".
bool has_extension(const std::string &path, const std::string &ext);
// Whether the extension names a format of 8-bit display values (PNG, JPEG, ...), which
// write_image tone-maps, rather than one of linear floats (EXR, HDR, TIFF, PFM).
bool is_display_format(const std::string &path);
// By extension ("-" and no extension: EXR): float formats get the linear values and the
// metadata; display formats auto exposure plus `exposure` stops, then tone_map().
void write_image(const std::string &path, const Image &img, const Metadata &meta = {}, double exposure = 0.0);

}  // namespace vp
