// Photons sampled from an image taken as a density, for the paper's 2D demo (its "Lena"
// figure): fitting a GMM to them shows what k Gaussians can represent, without any light
// transport in the way.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "io/photon_file.h"

namespace vp {

struct ImageDensity {
    int width = 0, height = 0;
    std::vector<double> lum;  // row-major from the top row, linear luminance
};

// Reads any image io/image.h reads ("-": stdin; 8-bit sRGB decoded to linear).
ImageDensity load_image_density(const std::string &path);

// n photons distributed as the luminance, on the plane z = 0, the image spanning
// [-extent/2, extent/2] horizontally (x right, y up) with square pixels. Each photon stores
// power 1 and the file records n paths, so the total flux is 1 W. Deterministic for a seed.
std::vector<Photon> sample_image_photons(const ImageDensity &img, size_t n, double extent, uint64_t seed);

}  // namespace vp
