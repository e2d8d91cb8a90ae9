#include "io/image.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBIW_ASSERT(x)
#include <stb/stb_image_write.h>

#include "util/error.h"
#include "io/stream.h"

namespace vp {

namespace {
// OpenEXR writes through an Imf::OStream, so the output can go through OutputFile (atomic,
// stdout). EXR needs seeks only for tiled/multipart files; we write scanlines in order.
class ExrOut : public Imf::OStream {
public:
    explicit ExrOut(OutputFile &out) : Imf::OStream(out.name().c_str()), out_(out) {}
    void write(const char c[], int n) override {
        out_.write(c, size_t(n));
        pos_ += uint64_t(n);
    }
    uint64_t tellp() override { return pos_; }
    void seekp(uint64_t pos) override {
        if (pos != pos_) throw Error(out_.name() + ": EXR writer asked to seek");
    }

private:
    OutputFile &out_;
    uint64_t pos_ = 0;
};

void stb_sink(void *ctx, void *data, int size) {
    static_cast<std::string *>(ctx)->append((const char *)data, size_t(size));
}

float srgb(float v) {
    v = std::clamp(v, 0.f, 1.f);
    return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f;
}

}  // namespace

bool has_extension(const std::string &path, const std::string &ext) {
    if (path.size() < ext.size()) return false;
    std::string t = path.substr(path.size() - ext.size());
    std::transform(t.begin(), t.end(), t.begin(), ::tolower);
    return t == ext;
}

void write_exr(const std::string &path, const Image &img, const Metadata &meta) {
    if (img.width <= 0 || img.height <= 0) fail("%s: cannot write an empty image", path.c_str());
    OutputFile out(path, force_binary());
    try {
        Imf::Header h(img.width, img.height);
        h.compression() = Imf::ZIP_COMPRESSION;
        for (const char *c : {"R", "G", "B"}) h.channels().insert(c, Imf::Channel(Imf::FLOAT));
        // A key given more than once (a provenance chain) is one attribute, its values on lines.
        for (const auto &kv : meta.entries())
            if (!h.findTypedAttribute<Imf::StringAttribute>(kv.first))
                h.insert(kv.first, Imf::StringAttribute(meta.joined(kv.first)));
        ExrOut os(out);
        Imf::OutputFile f(os, h);
        Imf::FrameBuffer fb;
        char *base = (char *)img.rgb.data();
        size_t xs = 3 * sizeof(float), ys = xs * size_t(img.width);
        fb.insert("R", Imf::Slice(Imf::FLOAT, base, xs, ys));
        fb.insert("G", Imf::Slice(Imf::FLOAT, base + 4, xs, ys));
        fb.insert("B", Imf::Slice(Imf::FLOAT, base + 8, xs, ys));
        f.setFrameBuffer(fb);
        f.writePixels(img.height);
    } catch (const Error &) {
        throw;
    } catch (const std::exception &e) {
        fail("%s: %s", path.c_str(), e.what());
    }
    out.commit();
}

Image read_exr(const std::string &path, Metadata *meta) {
    try {
        Imf::InputFile f(path.c_str());
        Imath::Box2i dw = f.header().dataWindow();
        int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
        Image img(w, h);
        Imf::FrameBuffer fb;
        size_t xs = 3 * sizeof(float), ys = xs * size_t(w);
        char *base = (char *)img.rgb.data() - (dw.min.x * long(xs)) - (dw.min.y * long(ys));
        const char *names[] = {"R", "G", "B"};
        for (int c = 0; c < 3; ++c)
            fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + 4 * c, xs, ys, 1, 1, 0.0));
        f.setFrameBuffer(fb);
        f.readPixels(dw.min.y, dw.max.y);
        if (meta) {
            for (auto it = f.header().begin(); it != f.header().end(); ++it)
                if (auto *s = dynamic_cast<const Imf::StringAttribute *>(&it.attribute()))
                    meta->add_foreign(it.name(), s->value());
        }
        return img;
    } catch (const std::exception &e) {
        fail("%s: %s", path.c_str(), e.what());
    }
}

double auto_exposure(const Image &img, double percentile) {
    std::vector<float> lum;
    lum.reserve(img.rgb.size() / 3);
    for (size_t i = 0; i + 2 < img.rgb.size(); i += 3) {
        float l = 0.2126f * img.rgb[i] + 0.7152f * img.rgb[i + 1] + 0.0722f * img.rgb[i + 2];
        if (l > 0 && std::isfinite(l)) lum.push_back(l);
    }
    if (lum.empty()) return 1.0;
    size_t k = std::min(lum.size() - 1, size_t(percentile * double(lum.size() - 1)));
    std::nth_element(lum.begin(), lum.begin() + long(k), lum.end());
    return lum[k] > 0 ? 1.0 / lum[k] : 1.0;
}

void write_png(const std::string &path, const Image &img, double exposure) {
    if (img.width <= 0 || img.height <= 0) fail("%s: cannot write an empty image", path.c_str());
    float scale = float(std::pow(2.0, exposure));
    std::vector<unsigned char> px(img.rgb.size());
    for (size_t i = 0; i < px.size(); ++i) {
        float v = img.rgb[i] * scale;
        px[i] = (unsigned char)std::lround(255 * srgb(std::isfinite(v) ? v : 0.f));
    }
    std::string data;
    if (!stbi_write_png_to_func(stb_sink, &data, img.width, img.height, 3, px.data(), img.width * 3))
        fail("%s: PNG encoding failed", path.c_str());
    OutputFile out(path, force_binary());
    out.write(data.data(), data.size());
    out.commit();
}

void write_image(const std::string &path, const Image &img, const Metadata &meta, double exposure) {
    if (has_extension(path, ".png")) {
        write_png(path, img, exposure + std::log2(auto_exposure(img)));
    } else if (has_extension(path, ".exr") || path == "-") {
        write_exr(path, img, meta);
    } else {
        fail("%s: unknown image type (use .exr or .png)", path.c_str());
    }
}

}  // namespace vp
