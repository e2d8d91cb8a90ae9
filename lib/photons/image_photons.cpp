#include "photons/image_photons.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "io/image.h"
#include "util/error.h"

namespace vp {

ImageDensity load_image_density(const std::string &path) {
    // Any format read_image reads, decoded to linear RGB (8-bit pixels from sRGB).
    Image rgb = to_display_window(read_image(path));
    ImageDensity img;
    img.width = rgb.width;
    img.height = rgb.height;
    img.lum.resize(size_t(rgb.width) * size_t(rgb.height));
    for (size_t i = 0; i < img.lum.size(); ++i)
        img.lum[i] = 0.2126 * rgb.rgb[3 * i] + 0.7152 * rgb.rgb[3 * i + 1] + 0.0722 * rgb.rgb[3 * i + 2];
    return img;
}

std::vector<Photon> sample_image_photons(const ImageDensity &img, size_t n, double extent, uint64_t seed) {
    std::vector<double> cdf(img.lum.size());
    double acc = 0;
    for (size_t i = 0; i < cdf.size(); ++i) cdf[i] = acc += img.lum[i];
    if (!(acc > 0)) fail("image is black: nothing to sample");
    double px = extent / img.width;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<Photon> out(n);
    for (auto &p : out) {
        size_t i = size_t(std::lower_bound(cdf.begin(), cdf.end(), u(rng) * acc) - cdf.begin());
        i = std::min(i, cdf.size() - 1);
        double x = double(i % size_t(img.width)) + u(rng), y = double(i / size_t(img.width)) + u(rng);
        p.pos = {float((x - 0.5 * img.width) * px), float((0.5 * img.height - y) * px), 0.f};
        p.power = {1.f, 1.f, 1.f};
        p.dir = {0.f, 0.f, -1.f};
    }
    return out;
}

}  // namespace vp
