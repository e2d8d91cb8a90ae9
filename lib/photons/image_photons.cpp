#include "photons/image_photons.h"

#include <algorithm>
#include <cmath>
#include <random>

#define STB_IMAGE_IMPLEMENTATION
#define STBI_FAILURE_USERMSG
#include <stb/stb_image.h>

#include "util/error.h"

namespace vp {

namespace {
double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
}  // namespace

ImageDensity load_image_density(const std::string &path) {
    int w, h, ch;
    unsigned char *px = stbi_load(path.c_str(), &w, &h, &ch, 3);
    if (!px) fail("%s: cannot read image: %s", path.c_str(), stbi_failure_reason());
    ImageDensity img;
    img.width = w;
    img.height = h;
    img.lum.resize(size_t(w) * size_t(h));
    for (size_t i = 0; i < img.lum.size(); ++i) {
        double r = srgb_to_linear(px[3 * i] / 255.0), g = srgb_to_linear(px[3 * i + 1] / 255.0),
               b = srgb_to_linear(px[3 * i + 2] / 255.0);
        img.lum[i] = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    }
    stbi_image_free(px);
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
