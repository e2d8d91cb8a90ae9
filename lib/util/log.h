// One way for library and tools to talk to the user: lines on stderr prefixed with the
// running tool's name ("gmm-fit: ..."), informational ones silenced by --quiet. Kept apart
// from cli/ so that library code that reports progress needs no option parser.
#pragma once
#include <string>

namespace vp {

const std::string &tool_name();
void set_tool_name(const std::string &name);

// --quiet: info() prints nothing; warnings and errors still do.
void set_quiet(bool q);
bool quiet();
void info(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
void warn(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace vp
