#include "io/image_ops.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"

namespace vp {

double luminance(const float *c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; }

void require_same_size(const Image &a, const Image &b, const std::string &what) {
    if (a.width != b.width || a.height != b.height)
        fail("%s: image sizes differ (%dx%d and %dx%d)", what.c_str(), a.width, a.height, b.width, b.height);
}

namespace {
PixelRect clip(const PixelRect &r, const Image &img) {
    PixelRect c{std::max(0, r.x0), std::max(0, r.y0), std::min(img.width, r.x1), std::min(img.height, r.y1)};
    if (c.x0 >= c.x1 || c.y0 >= c.y1)
        fail("the region %d,%d,%d,%d holds no pixel of the %dx%d image", r.x0, r.y0, r.x1, r.y1, img.width,
             img.height);
    return c;
}
}  // namespace

double relative_mse(const Image &a, const Image &ref, const PixelRect &rect) {
    require_same_size(a, ref, "relative MSE");
    PixelRect r = clip(rect, a);
    double se = 0, norm = 0;
    for (int y = r.y0; y < r.y1; ++y)
        for (int x = r.x0; x < r.x1; ++x)
            for (int c = 0; c < 3; ++c) {
                double d = double(a.at(x, y)[c]) - ref.at(x, y)[c];
                se += d * d;
                norm += double(ref.at(x, y)[c]) * ref.at(x, y)[c];
            }
    return norm > 0 ? se / norm : (se > 0 ? INFINITY : 0.0);
}

double relative_mse(const Image &a, const Image &ref) { return relative_mse(a, ref, PixelRect::whole(a)); }

Image add_images(const std::vector<Image> &imgs, bool mean) {
    if (imgs.empty()) fail("no images to add");
    Image acc = imgs[0];
    for (size_t i = 1; i < imgs.size(); ++i) {
        require_same_size(acc, imgs[i], "add");
        for (size_t j = 0; j < acc.rgb.size(); ++j) acc.rgb[j] += imgs[i].rgb[j];
    }
    if (mean)
        for (auto &v : acc.rgb) v /= float(imgs.size());
    return acc;
}

Image montage(const std::vector<Image> &imgs, int gap) {
    if (imgs.empty()) fail("no images for a montage");
    int w = 0, h = 0;
    for (const auto &im : imgs) {
        w += im.width;
        h = std::max(h, im.height);
    }
    Image out(w + gap * int(imgs.size() - 1), h);
    int x0 = 0;
    for (const auto &im : imgs) {
        for (int y = 0; y < im.height; ++y) std::copy(im.at(0, y), im.at(0, y) + 3 * im.width, out.at(x0, y));
        x0 += im.width + gap;
    }
    return out;
}

double flicker(const std::vector<Image> &frames, const PixelRect &rect) {
    if (frames.size() < 2) fail("flicker needs at least two frames");
    PixelRect r = clip(rect, frames[0]);
    double total = 0;
    for (size_t f = 1; f < frames.size(); ++f) {
        require_same_size(frames[f], frames[0], "flicker");
        double diff = 0, base = 0;
        for (int y = r.y0; y < r.y1; ++y)
            for (int x = r.x0; x < r.x1; ++x) {
                double a = luminance(frames[f - 1].at(x, y)), b = luminance(frames[f].at(x, y));
                diff += std::fabs(b - a);
                base += a;
            }
        if (!(base > 0)) fail("flicker: frame %zu is black in the region", f - 1);
        total += diff / base;
    }
    return total / double(frames.size() - 1);
}

}  // namespace vp
