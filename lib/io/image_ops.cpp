#include "io/image_ops.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>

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

Image add_images(const std::vector<Image> &imgs, bool mean, const std::vector<std::string> &names) {
    if (imgs.empty()) fail("no images to add");
    auto name = [&](size_t i) { return i < names.size() ? names[i] : strprintf("image %zu", i + 1); };
    const Image &first = imgs[0];
    int fw = first.display_width(), fh = first.display_height();
    int x0 = first.x0, y0 = first.y0, x1 = first.x0 + first.width, y1 = first.y0 + first.height;
    for (size_t i = 1; i < imgs.size(); ++i) {
        const Image &im = imgs[i];
        if (im.display_width() != fw || im.display_height() != fh)
            fail("%s and %s: image sizes differ (%dx%d and %dx%d)", name(0).c_str(), name(i).c_str(), fw, fh,
                 im.display_width(), im.display_height());
        x0 = std::min(x0, im.x0), y0 = std::min(y0, im.y0);
        x1 = std::max(x1, im.x0 + im.width), y1 = std::max(y1, im.y0 + im.height);
    }
    Image acc(x1 - x0, y1 - y0);
    for (const Image &im : imgs)
        for (int y = 0; y < im.height; ++y)
            for (int x = 0; x < im.width; ++x)
                for (int c = 0; c < 3; ++c) acc.at(x + im.x0 - x0, y + im.y0 - y0)[c] += im.at(x, y)[c];
    if (mean)
        for (auto &v : acc.rgb) v /= float(imgs.size());
    acc.x0 = x0, acc.y0 = y0, acc.full_width = fw, acc.full_height = fh;
    if (!acc.is_window()) acc.full_width = acc.full_height = 0;
    return acc;
}

namespace {
bool is_timing_key(const std::string &k) {
    return (k.rfind("time_", 0) == 0 || k.rfind("cpu_", 0) == 0) && k.size() > 2 &&
           k.compare(k.size() - 2, 2, "_s") == 0;
}

// The sum of a timing over the inputs, or nothing when one of them lacks it or is not a number.
std::optional<double> summed_timing(const std::vector<Metadata> &metas, const std::string &k) {
    double t = 0;
    for (const auto &m : metas) {
        auto v = m.get(k);
        char *end = nullptr;
        double x = v ? std::strtod(v->c_str(), &end) : 0;
        if (!v || *end) return std::nullopt;
        t += x;
    }
    return t;
}
}  // namespace

Metadata merged_metadata(const std::vector<Metadata> &metas, bool mean) {
    Metadata out;
    if (metas.empty()) return out;
    for (const auto &m : metas) out.append_provenance_of(m);
    std::vector<std::string> done = {"pg", "software"};
    for (const auto &kv : metas[0].entries()) {
        const std::string &k = kv.first;
        if (std::find(done.begin(), done.end(), k) != done.end()) continue;
        done.push_back(k);
        if (is_timing_key(k) && !mean) {
            if (auto t = summed_timing(metas, k)) out.set(k, strprintf("%.3f", *t));
            continue;
        }
        std::string v = metas[0].joined(k);
        bool same = true;
        for (const auto &m : metas) same = same && m.joined(k) == v;
        if (same)
            for (const auto &line : metas[0].get_all(k)) out.add_foreign(k, line);
    }
    out.set(mean ? "mean_of" : "sum_of", std::to_string(metas.size()));
    return out;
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
