#include "splat/source.h"

#include "io/any_file.h"

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <sys/stat.h>

#include "util/error.h"
#include "io/format_common.h"
#include "io/stream.h"

namespace vp {

SplatSource SplatSource::load(const std::string &path) {
    SplatSource s;
    s.path_ = path;
    InputStream in(path);
    AnyFile f = read_any(in, {FileKind::Gmm, FileKind::GmmTree});
    if (f.kind == FileKind::Gmm) {
        s.gmm_ = std::move(f.gmm);
        return s;
    }
    s.tree_ = std::move(f.tree);
    s.is_tree_ = true;
    const auto &nodes = s.tree_.nodes;
    s.depth_.assign(nodes.size(), 0);
    // Parents come after their children: walk from the root down.
    for (size_t i = nodes.size(); i-- > 0;) {
        if (nodes[i].is_leaf()) continue;
        s.depth_[nodes[i].left] = s.depth_[nodes[i].right] = s.depth_[i] + 1;
    }
    for (int d : s.depth_) s.max_level_ = std::max(s.max_level_, d);
    return s;
}

std::vector<Gaussian> SplatSource::gaussians(int level) const {
    std::vector<Gaussian> out;
    if (!is_tree_) return gmm_.components;
    if (level < 0 || level > max_level_) level = max_level_;
    for (size_t i = 0; i < tree_.nodes.size(); ++i)
        if (depth_[i] == level || (depth_[i] < level && tree_.nodes[i].is_leaf()))
            out.push_back(tree_.nodes[i].g);
    return out;
}

size_t SplatSource::count(int level) const {
    if (!is_tree_) return gmm_.components.size();
    if (level < 0 || level > max_level_) level = max_level_;
    size_t n = 0;
    for (size_t i = 0; i < tree_.nodes.size(); ++i)
        n += depth_[i] == level || (depth_[i] < level && tree_.nodes[i].is_leaf());
    return n;
}

glm::dvec3 SplatSource::total_power(int level) const {
    glm::dvec3 p(0.0);
    for (const Gaussian &g : gaussians(level)) p += g.power;
    return p;
}

namespace {
// Finds the single integer conversion; returns false if there is not exactly one.
bool find_conversion(const std::string &s, size_t &start, size_t &end, int &width, bool &zero) {
    int found = 0;
    for (size_t i = 0; i < s.size(); ++i) {
        if (s[i] != '%') continue;
        if (i + 1 < s.size() && s[i + 1] == '%') {
            ++i;
            continue;
        }
        size_t j = i + 1;
        bool z = j < s.size() && s[j] == '0';
        if (z) ++j;
        size_t digits = j;
        while (j < s.size() && std::isdigit((unsigned char)s[j])) ++j;
        if (j >= s.size() || s[j] != 'd' || j - digits > 2) return false;
        width = j > digits ? std::atoi(s.substr(digits, j - digits).c_str()) : 0;
        zero = z;
        start = i;
        end = j + 1;
        ++found;
        i = j;
    }
    return found == 1;
}

std::string unescape_percent(const std::string &s) {
    std::string out;
    for (size_t i = 0; i < s.size(); ++i) {
        out += s[i];
        if (s[i] == '%' && i + 1 < s.size() && s[i + 1] == '%') ++i;
    }
    return out;
}

bool exists(const std::string &path) {
    struct stat st;
    return ::stat(path.c_str(), &st) == 0;
}
}  // namespace

bool is_frame_pattern(const std::string &s) {
    size_t a, b;
    int w;
    bool z;
    return find_conversion(s, a, b, w, z);
}

std::string format_frame(const std::string &pattern, long n) {
    size_t a, b;
    int w;
    bool z;
    if (!find_conversion(pattern, a, b, w, z))
        fail("'%s' is not a frame pattern (it needs exactly one %%d, %%4d or %%04d)", pattern.c_str());
    char num[64];
    std::snprintf(num, sizeof num, z ? "%0*ld" : "%*ld", w, n);
    return unescape_percent(pattern.substr(0, a)) + num + unescape_percent(pattern.substr(b));
}

FrameRange parse_frame_range(const std::string &s) {
    auto number = [&](const std::string &w) {
        char *end = nullptr;
        long v = std::strtol(w.c_str(), &end, 10);
        if (w.empty() || *end != '\0') fail("--frames: '%s' is not FIRST:LAST or N", s.c_str());
        return v;
    };
    FrameRange r;
    size_t colon = s.find(':');
    if (colon == std::string::npos) {
        r.first = r.last = number(s);
    } else {
        r.first = number(s.substr(0, colon));
        r.last = number(s.substr(colon + 1));
    }
    if (r.last < r.first) fail("--frames: last frame %ld before first %ld", r.last, r.first);
    return r;
}

std::vector<FrameFile> expand_frames(const std::string &pattern, std::optional<FrameRange> range) {
    std::vector<FrameFile> out;
    if (range) {
        for (long n = range->first; n <= range->last; ++n) out.push_back({n, format_frame(pattern, n)});
        return out;
    }
    long first = -1;
    for (long n = 0; n <= 4 && first < 0; ++n)
        if (exists(format_frame(pattern, n))) first = n;
    if (first < 0) fail("%s: no such files (looked for frames 0 to 4)", pattern.c_str());
    for (long n = first; exists(format_frame(pattern, n)); ++n) out.push_back({n, format_frame(pattern, n)});
    return out;
}

}  // namespace vp
