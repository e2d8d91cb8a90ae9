#include "util/log.h"

#include <cstdarg>
#include <cstdio>

#include "util/error.h"

namespace vp {

namespace {
std::string g_tool = "vpgmm";
bool g_quiet = false;

void print_line(const char *kind, const char *fmt, va_list ap) {
    std::string s = vstrprintf(fmt, ap);
    std::fprintf(stderr, "%s: %s%s\n", g_tool.c_str(), kind, s.c_str());
}
}  // namespace

const std::string &tool_name() { return g_tool; }
void set_tool_name(const std::string &name) { g_tool = name; }
void set_quiet(bool q) { g_quiet = q; }
bool quiet() { return g_quiet; }

void info(const char *fmt, ...) {
    if (g_quiet) return;
    va_list ap;
    va_start(ap, fmt);
    print_line("", fmt, ap);
    va_end(ap);
}

void warn(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    print_line("warning: ", fmt, ap);
    va_end(ap);
}

}  // namespace vp
