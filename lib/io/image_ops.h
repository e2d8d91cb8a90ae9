// Image arithmetic for comparing renders: the error measures the benchmarks and examples
// report, merging crops and seeds, side-by-side previews, and the flicker of an animation.
#pragma once
#include <string>
#include <vector>

#include "io/image.h"

namespace vp {

struct PixelRect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // x0 <= x < x1, y0 <= y < y1
    static PixelRect whole(const Image &img) { return {0, 0, img.width, img.height}; }
};

void require_same_size(const Image &a, const Image &b, const std::string &what);

// sum (a - ref)^2 / sum ref^2 over all channels of the rectangle.
double relative_mse(const Image &a, const Image &ref, const PixelRect &r);
double relative_mse(const Image &a, const Image &ref);

// Sum, or mean, of crop tiles (or seeds) of one image: the pixels go into the union of their data
// windows, inside their common display window (Error naming names[i] when those differ).
Image add_images(const std::vector<Image> &imgs, bool mean, const std::vector<std::string> &names = {});

// The header of such a sum: attributes every input agrees on are kept, the timings (time_*_s,
// cpu_*_s) summed for a sum, the rest (crop, command, ...) dropped; the inputs' provenance
// chains are kept once each. The caller adds its own provenance line.
Metadata merged_metadata(const std::vector<Metadata> &metas, bool mean);

// The images in a row, gap pixels apart, each scaled by 2^exposure times `scale`.
Image montage(const std::vector<Image> &imgs, int gap);

// Mean over consecutive frames of sum |L_f - L_f-1| / sum L_f-1 (luminance, inside r): the
// frame-to-frame relative change where the true image does not change.
double flicker(const std::vector<Image> &frames, const PixelRect &r);

double luminance(const float *rgb);

}  // namespace vp
