// vpgmm-oiio.so: the only code that links OpenImageIO (see io/oiio_plugin.h for why).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

#include "io/oiio_plugin.h"

namespace {
void set_error(char *err, size_t errn, const std::string &msg) {
    if (errn) std::snprintf(err, errn, "%s", msg.c_str());
}

float srgb_to_linear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }
}  // namespace

extern "C" __attribute__((visibility("default"))) int vp_oiio_write(const char *path, const VpOiioImage *img,
                                                                    const char *const *keys,
                                                                    const char *const *values, int n,
                                                                    int eight_bit, char *err, size_t errn) {
    auto out = OIIO::ImageOutput::create(path);
    if (!out) {
        set_error(err, errn, "no image format for this extension (" + OIIO::geterror() + ")");
        return 1;
    }
    OIIO::ImageSpec spec(img->width, img->height, 3,
                         eight_bit ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT);
    spec.x = img->x;
    spec.y = img->y;
    spec.full_width = img->full_width;
    spec.full_height = img->full_height;
    for (int i = 0; i < n; ++i) spec.attribute(keys[i], values[i]);
    if (eight_bit) spec.attribute("oiio:ColorSpace", "sRGB");
    if (!out->open(path, spec) || !out->write_image(OIIO::TypeDesc::FLOAT, img->rgb) || !out->close()) {
        set_error(err, errn, out->geterror());
        return 1;
    }
    return 0;
}

extern "C" __attribute__((visibility("default"))) int vp_oiio_read(const char *path, VpOiioImage *img,
                                                                   void (*meta)(void *, const char *,
                                                                                const char *),
                                                                   void *ctx, char *err, size_t errn) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
        set_error(err, errn, OIIO::geterror());
        return 1;
    }
    const OIIO::ImageSpec &spec = in->spec();
    int nc = spec.nchannels;
    if (spec.width <= 0 || spec.height <= 0 || nc <= 0) {
        set_error(err, errn, "empty image");
        return 1;
    }
    std::vector<float> px(size_t(spec.width) * size_t(spec.height) * size_t(nc));
    if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, px.data())) {
        set_error(err, errn, in->geterror());
        return 1;
    }
    bool encoded =
        spec.format.basetype == OIIO::TypeDesc::UINT8 || spec.format.basetype == OIIO::TypeDesc::UINT16;
    size_t np = size_t(spec.width) * size_t(spec.height);
    float *rgb = static_cast<float *>(std::malloc(np * 3 * sizeof(float)));
    if (!rgb) {
        set_error(err, errn, "out of memory");
        return 1;
    }
    for (size_t i = 0; i < np; ++i)
        for (int c = 0; c < 3; ++c) {
            // Grey (1 or 2 channels) fills R, G and B; channels past RGB (alpha) are dropped.
            float v = px[i * size_t(nc) + size_t(nc < 3 ? 0 : c)];
            rgb[i * 3 + size_t(c)] = encoded ? srgb_to_linear(v) : v;
        }
    img->width = spec.width;
    img->height = spec.height;
    img->x = spec.x;
    img->y = spec.y;
    img->full_width = spec.full_width;
    img->full_height = spec.full_height;
    img->rgb = rgb;
    for (const auto &p : spec.extra_attribs)
        if (p.type() == OIIO::TypeString || p.type() == OIIO::TypeInt || p.type() == OIIO::TypeFloat)
            meta(ctx, p.name().c_str(), p.get_string().c_str());
    return 0;
}

extern "C" __attribute__((visibility("default"))) void vp_oiio_free(void *p) { std::free(p); }
