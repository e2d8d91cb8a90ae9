#include "io/plugin.h"

#include <dlfcn.h>
#include <unistd.h>

#include "util/error.h"

namespace vp {

std::vector<void *> load_plugin(const std::string &file, std::initializer_list<const char *> symbols,
                                const std::string &why, const std::string &library) {
    char exe[4096];
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    std::string dir = n > 0 ? std::string(exe, size_t(n)) : std::string();
    dir = dir.substr(0, dir.find_last_of('/') + 1);
    std::string errors;
    for (const std::string &cand : {dir + file, dir + "../lib/vpgmm/" + file, file}) {
        void *h = dlopen(cand.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!h) {
            errors += std::string("\n  ") + dlerror();
            continue;
        }
        std::vector<void *> out;
        for (const char *s : symbols)
            if (void *p = dlsym(h, s)) out.push_back(p);
        if (out.size() == symbols.size()) return out;
        errors += "\n  " + cand + ": not a " + file.substr(0, file.find('.')) + " plugin";
    }
    fail("%s: needs %s, but its plugin %s was not found:%s", why.c_str(), library.c_str(), file.c_str(),
         errors.c_str());
}

}  // namespace vp
