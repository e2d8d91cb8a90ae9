// The C interface of the OpenImageIO plugin (lib/io/oiio/vpgmm-oiio.cpp, built as
// vpgmm-oiio.so beside the tools). Loading libOpenImageIO costs ~0.3 s per process (its
// ~250 shared libraries), so no tool links it: io/image.cpp dlopens the plugin only for
// formats it does not write or read itself (EXR, PNG, HDR and what stb_image reads stay
// direct, so renders, tiles and scripts never pay for it).
#pragma once
#include <cstddef>

extern "C" {

struct VpOiioImage {
    int width, height;            // the pixels held (the data window)
    int x, y;                     // the data window's origin in the display window
    int full_width, full_height;  // the display window
    float *rgb;                   // row-major from the top row, 3 floats a pixel
};

// Writes img to path in the format its extension names: floats when eight_bit is 0, else
// values in [0, 1] (already tone-mapped and display-encoded) as 8 bits. keys/values: string
// attributes. Returns 0, or 1 with a message in err.
typedef int (*VpOiioWrite)(const char *path, const VpOiioImage *img, const char *const *keys,
                           const char *const *values, int n, int eight_bit, char *err, size_t errn);
// Reads the RGB of any image OIIO reads (grey repeated, alpha dropped) as linear floats
// (8/16-bit integer pixels taken as sRGB-encoded); img->rgb is malloc'd (free with VpOiioFree).
// Each string attribute goes to meta(ctx, name, value).
typedef int (*VpOiioRead)(const char *path, VpOiioImage *img,
                          void (*meta)(void *ctx, const char *key, const char *value), void *ctx, char *err,
                          size_t errn);
typedef void (*VpOiioFree)(void *p);
}
