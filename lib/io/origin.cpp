#include "io/origin.h"

#include <cstdlib>

#include "util/error.h"
#include "util/log.h"

namespace vp {

void check_same_origin(const Origin &a, const Origin &b, bool frame, bool force) {
    auto differ = [&](const char *key) {
        auto x = a.meta->get(key), y = b.meta->get(key);
        if (!x || !y) return false;
        // Frames are numbers written as %g or %.17g by different tools: compare their values.
        if (std::string(key) == "frame")
            return std::strtod(x->c_str(), nullptr) != std::strtod(y->c_str(), nullptr);
        return *x != *y;
    };
    for (const char *key : {"scene_crc32", "frame"}) {
        if (std::string(key) == "frame" && !frame) continue;
        if (!differ(key)) continue;
        std::string what = strprintf("%s and %s: %s differs (%s from scene %s, %s from scene %s)",
                                     a.name.c_str(), b.name.c_str(), key, a.meta->get(key)->c_str(),
                                     a.meta->get("scene").value_or("?").c_str(), b.meta->get(key)->c_str(),
                                     b.meta->get("scene").value_or("?").c_str());
        if (force)
            warn("%s; used together (--force)", what.c_str());
        else
            fail("%s; not made for each other (--force uses them anyway)", what.c_str());
    }
}

Metadata scene_origin(const std::string &scene_path, double frame, uint32_t scene_crc32) {
    Metadata m;
    m.set("scene", scene_path);
    m.set("scene_crc32", strprintf("%08x", scene_crc32));
    m.set("frame", strprintf("%.17g", frame));
    return m;
}

}  // namespace vp
