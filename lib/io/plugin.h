// The tools' plugins: shared objects beside the tool (the build tree's bin/) or in
// PREFIX/lib/vpgmm/ for installed tools, loaded by dlopen only when a run needs their library,
// so that no other run pays for loading it (vpgmm-oiio.so: OpenImageIO, ~0.3 s a process;
// vpgmm-vdb.so: OpenVDB, whose 69 000 symbol relocations cost ~60 ms of every start;
// docs/building.md).
#pragma once
#include <initializer_list>
#include <string>
#include <vector>

namespace vp {

// The addresses of `symbols` in the plugin `file` (e.g. "vpgmm-vdb.so"), loaded at the first
// call and kept: tried beside the running program, in ../lib/vpgmm/ from it, then by name (a
// copy linked into the program at start, as the unit tests and sanitizer builds do, or one
// on the library path). Throws Error "WHY: needs LIBRARY, but its plugin FILE was not found"
// with each try's reason when none has every symbol.
std::vector<void *> load_plugin(const std::string &file, std::initializer_list<const char *> symbols,
                                const std::string &why, const std::string &library);

}  // namespace vp
