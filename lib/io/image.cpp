#include "io/image.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <unistd.h>

#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBIW_ASSERT(x)
#include <stb/stb_image_write.h>
#define STB_IMAGE_IMPLEMENTATION
#define STBI_FAILURE_USERMSG
#include <stb/stb_image.h>

#include "util/error.h"
#include "io/oiio_plugin.h"
#include "io/plugin.h"
#include "io/stream.h"

namespace vp {

namespace {
// OpenEXR writes through an Imf::OStream into memory, and the bytes go to the OutputFile
// (atomic, stdout) once the file is whole: a scan-line file's offset table sits before the
// pixels and is written last, by a seek back, which a pipe could not take (readers then find
// a table of zeros, call the file incomplete and rebuild it by scanning).
class ExrOut : public Imf::OStream {
public:
    explicit ExrOut(const std::string &name) : Imf::OStream(name.c_str()) {}
    void write(const char c[], int n) override {
        const size_t end = pos_ + size_t(n);
        if (end > bytes_.size()) bytes_.resize(end);
        std::memcpy(&bytes_[pos_], c, size_t(n));
        pos_ = end;
    }
    uint64_t tellp() override { return pos_; }
    void seekp(uint64_t pos) override {
        if (pos > bytes_.size())
            throw Error(std::string(fileName()) + ": EXR writer asked to seek past the end");
        pos_ = size_t(pos);
    }
    const std::string &bytes() const { return bytes_; }

private:
    std::string bytes_;
    size_t pos_ = 0;
};

// The whole file in memory, so that a pipe reads like a file (EXR readers seek).
class ExrIn : public Imf::IStream {
public:
    ExrIn(const std::string &data, const std::string &name) : Imf::IStream(name.c_str()), data_(data) {}
    bool read(char c[], int n) override {
        if (n < 0 || pos_ + uint64_t(n) > data_.size())
            throw Error(std::string(fileName()) + ": truncated EXR");
        std::memcpy(c, data_.data() + pos_, size_t(n));
        pos_ += uint64_t(n);
        return pos_ < data_.size();
    }
    uint64_t tellg() override { return pos_; }
    void seekg(uint64_t pos) override { pos_ = pos; }

private:
    const std::string &data_;
    uint64_t pos_ = 0;
};

void stb_sink(void *ctx, void *data, int size) {
    static_cast<std::string *>(ctx)->append((const char *)data, size_t(size));
}

float srgb(float v) {
    v = std::clamp(v, 0.f, 1.f);
    return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f;
}
float srgb_to_linear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

std::string read_all_bytes(const std::string &path) {
    InputStream in(path);
    std::string data;
    char buf[1 << 16];
    while (size_t n = in.read(buf, sizeof buf)) data.append(buf, n);
    return data;
}

std::string shown(const std::string &path) { return path == "-" ? "(stdin)" : path; }

// Attribute names written as they are: the EXR standard attributes a user may set, and any
// already namespaced ("vendor:name").
bool unprefixed(const std::string &key) {
    static const char *const standard[] = {"software",  "owner",        "comments", "capDate",
                                           "utcOffset", "hostComputer", "artist",   "copyright"};
    for (const char *s : standard)
        if (key == s) return true;
    return key.find(':') != std::string::npos;
}

// Typed attributes: an integer that fits 32 bits is an int, a number with a point or an
// exponent a double (read back in its shortest exact form: "0.250" reads as "0.25"); all else,
// 64-bit seeds included, stays a string.
bool parse_int(const std::string &s, int *v) {
    if (s.empty() || s.size() > 11 || s.find_first_not_of("-0123456789") != std::string::npos) return false;
    char *end = nullptr;
    errno = 0;
    long long x = std::strtoll(s.c_str(), &end, 10);
    if (errno || *end || x < INT32_MIN || x > INT32_MAX || std::to_string(x) != s) return false;
    *v = int(x);
    return true;
}
std::string format_double(double v) {
    char buf[40];
    for (int prec = 6; prec <= 17; ++prec) {
        std::snprintf(buf, sizeof buf, "%.*g", prec, v);
        if (std::strtod(buf, nullptr) == v) break;
    }
    return buf;
}
bool parse_double(const std::string &s, double *v) {
    if (s.empty() || s.find_first_not_of("0123456789.eE+-") != std::string::npos ||
        s.find_first_of(".eE") == std::string::npos || (s.find_first_of("0123456789") != 0 && s[0] != '-'))
        return false;
    char *end = nullptr;
    double x = std::strtod(s.c_str(), &end);
    if (*end || !std::isfinite(x)) return false;
    *v = x;
    return true;
}

// ---- the OpenImageIO plugin -----------------------------------------------------------------
struct Plugin {
    VpOiioWrite write = nullptr;
    VpOiioRead read = nullptr;
    VpOiioFree free = nullptr;
};

// Loaded at the first call (a failed load throws, and the next call tries again).
const Plugin &plugin(const std::string &why) {
    static const Plugin p = [&] {
        const std::vector<void *> f = load_plugin(
            "vpgmm-oiio.so", {"vp_oiio_write", "vp_oiio_read", "vp_oiio_free"}, why, "OpenImageIO");
        return Plugin{reinterpret_cast<VpOiioWrite>(f[0]), reinterpret_cast<VpOiioRead>(f[1]),
                      reinterpret_cast<VpOiioFree>(f[2])};
    }();
    return p;
}

// A temporary file with the given extension (OpenImageIO chooses formats by it).
std::string temp_path(const std::string &ext) {
    const char *t = std::getenv("TMPDIR");
    std::string tmpl = std::string(t && *t ? t : "/tmp") + "/vpgmm-XXXXXX" + ext;
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back(0);
    int fd = mkstemps(buf.data(), int(ext.size()));
    if (fd < 0) fail("%s: cannot create a temporary file: %s", tmpl.c_str(), std::strerror(errno));
    close(fd);
    return buf.data();
}

std::string extension_of(const std::string &path) {
    size_t slash = path.find_last_of('/'), dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    return path.substr(dot);
}

void meta_sink(void *ctx, const char *key, const char *value) {
    std::string k = key;
    auto *m = static_cast<Metadata *>(ctx);
    if (k.rfind("vpgmm:", 0) == 0)
        m->add_foreign(k.substr(6), value);
    else
        m->add_foreign(k, value);
}

Image read_oiio(const std::string &path, const std::string &data, Metadata *meta) {
    const Plugin &p = plugin(shown(path));
    // A pipe is spooled to a file: OpenImageIO's readers want a name.
    std::string file = path, tmp;
    if (path == "-") {
        file = tmp = temp_path("");
        FILE *f = std::fopen(tmp.c_str(), "wb");
        bool ok = f && std::fwrite(data.data(), 1, data.size(), f) == data.size();
        if (f) ok = std::fclose(f) == 0 && ok;
        if (!ok) {
            unlink(tmp.c_str());
            fail("%s: cannot spool the input to %s", shown(path).c_str(), tmp.c_str());
        }
    }
    VpOiioImage v{};
    char err[1024] = "";
    Metadata m;
    int rc = p.read(file.c_str(), &v, meta_sink, &m, err, sizeof err);
    if (!tmp.empty()) unlink(tmp.c_str());
    if (rc) fail("%s: cannot read image: %s", shown(path).c_str(), err);
    Image img(v.width, v.height);
    std::memcpy(img.rgb.data(), v.rgb, img.rgb.size() * sizeof(float));
    p.free(v.rgb);
    img.x0 = v.x;
    img.y0 = v.y;
    img.full_width = v.full_width;
    img.full_height = v.full_height;
    if (!img.is_window()) img.full_width = img.full_height = 0;
    if (meta)
        for (const auto &kv : m.entries()) meta->add_foreign(kv.first, kv.second);
    return img;
}

Image read_stb(const std::string &path, const std::string &data) {
    int w, h, ch;
    auto *bytes = reinterpret_cast<const stbi_uc *>(data.data());
    int n = int(data.size());
    Image img;
    if (stbi_is_hdr_from_memory(bytes, n)) {
        float *px = stbi_loadf_from_memory(bytes, n, &w, &h, &ch, 3);
        if (!px) fail("%s: cannot read image: %s", shown(path).c_str(), stbi_failure_reason());
        img = Image(w, h);
        std::memcpy(img.rgb.data(), px, img.rgb.size() * sizeof(float));
        stbi_image_free(px);
    } else {
        unsigned char *px = stbi_load_from_memory(bytes, n, &w, &h, &ch, 3);
        if (!px) fail("%s: cannot read image: %s", shown(path).c_str(), stbi_failure_reason());
        img = Image(w, h);
        for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = srgb_to_linear(px[i] / 255.f);
        stbi_image_free(px);
    }
    return img;
}

Image read_exr_bytes(const std::string &path, const std::string &data, Metadata *meta) {
    try {
        ExrIn is(data, shown(path));
        Imf::InputFile f(is);
        Imath::Box2i dw = f.header().dataWindow(), disp = f.header().displayWindow();
        int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
        Image img(w, h);
        img.x0 = dw.min.x - disp.min.x;
        img.y0 = dw.min.y - disp.min.y;
        img.full_width = disp.max.x - disp.min.x + 1;
        img.full_height = disp.max.y - disp.min.y + 1;
        if (!img.is_window()) img.full_width = img.full_height = 0;
        Imf::FrameBuffer fb;
        size_t xs = 3 * sizeof(float), ys = xs * size_t(w);
        char *base = (char *)img.rgb.data() - (dw.min.x * long(xs)) - (dw.min.y * long(ys));
        const char *names[] = {"R", "G", "B"};
        bool grey = !f.header().channels().findChannel("R") && f.header().channels().findChannel("Y");
        for (int c = 0; c < 3; ++c)
            fb.insert(grey ? "Y" : names[c], Imf::Slice(Imf::FLOAT, base + 4 * c, xs, ys, 1, 1, 0.0));
        f.setFrameBuffer(fb);
        f.readPixels(dw.min.y, dw.max.y);
        if (meta) {
            for (auto it = f.header().begin(); it != f.header().end(); ++it) {
                std::string name = it.name(), value;
                const Imf::Attribute &a = it.attribute();
                if (auto *s = dynamic_cast<const Imf::StringAttribute *>(&a))
                    value = s->value();
                else if (auto *i = dynamic_cast<const Imf::IntAttribute *>(&a))
                    value = std::to_string(i->value());
                else if (auto *d = dynamic_cast<const Imf::DoubleAttribute *>(&a))
                    value = format_double(d->value());
                else if (auto *fl = dynamic_cast<const Imf::FloatAttribute *>(&a))
                    value = format_double(double(fl->value()));
                else
                    continue;
                // A provenance chain is one attribute, its values on lines.
                std::string key = name.rfind("vpgmm:", 0) == 0 ? name.substr(6) : name;
                size_t start = 0;
                do {
                    size_t nl = value.find('\n', start);
                    meta->add_foreign(key, value.substr(start, nl == std::string::npos ? nl : nl - start));
                    start = nl == std::string::npos ? nl : nl + 1;
                } while (start != std::string::npos);
            }
        }
        return img;
    } catch (const Error &) {
        throw;
    } catch (const std::exception &e) {
        fail("%s: %s", shown(path).c_str(), e.what());
    }
}

void write_bytes(const std::string &path, const std::string &data) {
    OutputFile out(path, force_binary());
    out.write(data.data(), data.size());
    out.commit();
}

// 8-bit display values: exposure, tone curve, sRGB transfer.
std::vector<unsigned char> display_bytes(const Image &img, double exposure, bool curve = true) {
    float scale = float(std::pow(2.0, exposure));
    std::vector<unsigned char> px(img.rgb.size());
    for (size_t i = 0; i + 2 < px.size(); i += 3) {
        float c[3];
        for (int k = 0; k < 3; ++k) {
            float v = img.rgb[i + size_t(k)] * scale;
            c[k] = std::isfinite(v) ? v : 0.f;
        }
        if (curve) tone_map(c);
        for (int k = 0; k < 3; ++k) px[i + size_t(k)] = (unsigned char)std::lround(255 * srgb(c[k]));
    }
    return px;
}
}  // namespace

Image to_display_window(const Image &img) {
    if (!img.is_window()) return img;
    Image out(img.display_width(), img.display_height());
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            int X = x + img.x0, Y = y + img.y0;
            if (X < 0 || Y < 0 || X >= out.width || Y >= out.height) continue;
            std::memcpy(out.at(X, Y), img.at(x, y), 3 * sizeof(float));
        }
    return out;
}

Image data_window(const Image &img, int x0, int y0, int x1, int y1) {
    x0 = std::clamp(x0, 0, img.width), x1 = std::clamp(x1, x0, img.width);
    y0 = std::clamp(y0, 0, img.height), y1 = std::clamp(y1, y0, img.height);
    if (x0 >= x1 || y0 >= y1) fail("the window %d,%d,%d,%d holds no pixel", x0, y0, x1, y1);
    Image out(x1 - x0, y1 - y0);
    for (int y = y0; y < y1; ++y)
        std::memcpy(out.at(0, y - y0), img.at(x0, y), size_t(x1 - x0) * 3 * sizeof(float));
    out.x0 = x0, out.y0 = y0, out.full_width = img.width, out.full_height = img.height;
    if (!out.is_window()) out.full_width = out.full_height = 0;
    return out;
}

bool has_extension(const std::string &path, const std::string &ext) {
    if (path.size() < ext.size()) return false;
    std::string t = path.substr(path.size() - ext.size());
    std::transform(t.begin(), t.end(), t.begin(), ::tolower);
    return t == ext;
}

bool is_display_format(const std::string &path) {
    for (const char *e : {".exr", ".hdr", ".tif", ".tiff", ".pfm", ".fits"})
        if (has_extension(path, e)) return false;
    return path != "-" && !extension_of(path).empty();
}

void write_exr(const std::string &path, const Image &img, const Metadata &meta) {
    if (img.width <= 0 || img.height <= 0) fail("%s: cannot write an empty image", path.c_str());
    OutputFile out(path, force_binary());
    try {
        Imath::Box2i disp(Imath::V2i(0, 0), Imath::V2i(img.display_width() - 1, img.display_height() - 1));
        Imath::Box2i dw(Imath::V2i(img.x0, img.y0),
                        Imath::V2i(img.x0 + img.width - 1, img.y0 + img.height - 1));
        Imf::Header h(disp, dw);
        h.compression() = Imf::ZIP_COMPRESSION;
        for (const char *c : {"R", "G", "B"}) h.channels().insert(c, Imf::Channel(Imf::FLOAT));
        // A key given more than once (a provenance chain) is one attribute, its values on lines.
        for (const auto &kv : meta.entries()) {
            std::string name = unprefixed(kv.first) ? kv.first : "vpgmm:" + kv.first;
            if (h.find(name) != h.end()) continue;
            std::string v = meta.joined(kv.first);
            int i;
            double d;
            if (parse_int(v, &i))
                h.insert(name, Imf::IntAttribute(i));
            else if (parse_double(v, &d))
                h.insert(name, Imf::DoubleAttribute(d));
            else
                h.insert(name, Imf::StringAttribute(v));
        }
        if (h.find("software") == h.end()) {
            std::string tool = run_tool_name().empty() ? "vpgmm" : run_tool_name();
            h.insert("software", Imf::StringAttribute(tool + " (vpgmm " + kVersion + ")"));
        }
        ExrOut os(out.name());
        {
            Imf::OutputFile f(os, h);  // its destructor writes the offset table
            Imf::FrameBuffer fb;
            size_t xs = 3 * sizeof(float), ys = xs * size_t(img.width);
            char *base = (char *)img.rgb.data() - (img.x0 * long(xs)) - (img.y0 * long(ys));
            fb.insert("R", Imf::Slice(Imf::FLOAT, base, xs, ys));
            fb.insert("G", Imf::Slice(Imf::FLOAT, base + 4, xs, ys));
            fb.insert("B", Imf::Slice(Imf::FLOAT, base + 8, xs, ys));
            f.setFrameBuffer(fb);
            f.writePixels(img.height);
        }
        out.write(os.bytes().data(), os.bytes().size());
    } catch (const Error &) {
        throw;
    } catch (const std::exception &e) {
        fail("%s: %s", path.c_str(), e.what());
    }
    out.commit();
}

Image read_image(const std::string &path, Metadata *meta) {
    std::string data = read_all_bytes(path);
    static const unsigned char exr_magic[4] = {0x76, 0x2f, 0x31, 0x01};
    if (data.size() >= 4 && std::memcmp(data.data(), exr_magic, 4) == 0)
        return read_exr_bytes(path, data, meta);
    int w, h, ch;
    if (data.size() < size_t(INT32_MAX) &&
        stbi_info_from_memory(reinterpret_cast<const stbi_uc *>(data.data()), int(data.size()), &w, &h, &ch))
        return read_stb(path, data);
    if (data.empty()) fail("%s: empty file, not an image", shown(path).c_str());
    return read_oiio(path, data, meta);
}

// lib/splat/shaders.cpp's display shader mirrors this in GLSL: keep them in step.
void tone_map(float c[3]) {
    // Linear up to the knee, then an exponential shoulder with slope 1 at the knee that
    // approaches 1: f(x) = k + (1 - k) (1 - exp(-(x - k) / (1 - k))).
    const float knee = 0.8f;
    auto curve = [&](float x) {
        return x <= knee ? x : knee + (1 - knee) * (1 - std::exp(-(x - knee) / (1 - knee)));
    };
    for (int k = 0; k < 3; ++k) c[k] = std::max(c[k], 0.f);
    float m = std::max({c[0], c[1], c[2]});
    if (m <= knee) return;
    float lum = 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2];
    float s = curve(m) / m;
    for (int k = 0; k < 3; ++k) c[k] *= s;
    // Scaling by the largest channel darkens a bright pixel more than its luminance asks:
    // give the difference back as white, which keeps the hue and approaches white smoothly.
    float have = 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2], want = curve(lum);
    if (want > have && have < 1) {
        float t = std::min(1.f, (want - have) / (1 - have));
        for (int k = 0; k < 3; ++k) c[k] += t * (1 - c[k]);
    }
}

double auto_exposure(const Image &img, double percentile) {
    std::vector<float> peak;
    peak.reserve(img.rgb.size() / 3);
    for (size_t i = 0; i + 2 < img.rgb.size(); i += 3) {
        float m = std::max({img.rgb[i], img.rgb[i + 1], img.rgb[i + 2]});
        if (m > 0 && std::isfinite(m)) peak.push_back(m);
    }
    if (peak.empty()) return 1.0;
    size_t k = std::min(peak.size() - 1, size_t(percentile * double(peak.size() - 1)));
    std::nth_element(peak.begin(), peak.begin() + long(k), peak.end());
    return peak[k] > 0 ? 1.0 / peak[k] : 1.0;
}

void write_png(const std::string &path, const Image &img, double exposure, bool curve) {
    if (img.width <= 0 || img.height <= 0) fail("%s: cannot write an empty image", path.c_str());
    std::vector<unsigned char> px = display_bytes(img, exposure, curve);
    std::string data;
    if (!stbi_write_png_to_func(stb_sink, &data, img.width, img.height, 3, px.data(), img.width * 3))
        fail("%s: PNG encoding failed", path.c_str());
    write_bytes(path, data);
}

void write_image(const std::string &path, const Image &img, const Metadata &meta, double exposure) {
    if (img.width <= 0 || img.height <= 0) fail("%s: cannot write an empty image", path.c_str());
    if (path == "-" || extension_of(path).empty() || has_extension(path, ".exr"))
        return write_exr(path, img, meta);
    if (has_extension(path, ".png")) return write_png(path, img, exposure + std::log2(auto_exposure(img)));
    if (has_extension(path, ".hdr")) {
        // Radiance HDR has no data window: a tile is written in its full frame.
        Image full = to_display_window(img);
        std::string data;
        if (!stbi_write_hdr_to_func(stb_sink, &data, full.width, full.height, 3, full.rgb.data()))
            fail("%s: HDR encoding failed", path.c_str());
        return write_bytes(path, data);
    }
    const Plugin &p = plugin(path);
    bool display = is_display_format(path);
    Image src = display ? to_display_window(img) : img;
    std::vector<float> px = src.rgb;
    if (display) {
        std::vector<unsigned char> b = display_bytes(src, exposure + std::log2(auto_exposure(src)));
        for (size_t i = 0; i < px.size(); ++i) px[i] = float(b[i]) / 255.f;
    }
    std::vector<std::string> seen, keys, values;
    for (const auto &kv : meta.entries()) {
        if (std::find(seen.begin(), seen.end(), kv.first) != seen.end()) continue;
        seen.push_back(kv.first);
        keys.push_back(unprefixed(kv.first) ? kv.first : "vpgmm:" + kv.first);
        values.push_back(meta.joined(kv.first));
    }
    if (std::find(keys.begin(), keys.end(), "software") == keys.end()) {
        keys.push_back("software");
        values.push_back((run_tool_name().empty() ? "vpgmm" : run_tool_name()) + " (vpgmm " + kVersion + ")");
    }
    std::vector<const char *> kp, vp_;
    for (size_t i = 0; i < keys.size(); ++i) kp.push_back(keys[i].c_str()), vp_.push_back(values[i].c_str());
    VpOiioImage v{src.width,           src.height,           src.x0,   src.y0,
                  src.display_width(), src.display_height(), px.data()};
    std::string tmp = temp_path(extension_of(path));
    char err[1024] = "";
    int rc =
        p.write(tmp.c_str(), &v, kp.data(), vp_.data(), int(kp.size()), display ? 1 : 0, err, sizeof err);
    std::string data;
    if (!rc) {
        try {
            data = read_all_bytes(tmp);
        } catch (...) {
            unlink(tmp.c_str());
            throw;
        }
    }
    unlink(tmp.c_str());
    if (rc) fail("%s: %s", path.c_str(), err);
    write_bytes(path, data);
}

}  // namespace vp
