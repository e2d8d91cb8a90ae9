#include "io/vdb_grid.h"

#include <cstdlib>
#include <cstring>
#include <memory>

#include "io/plugin.h"
#include "io/vdb_plugin.h"
#include "util/error.h"

namespace vp {

namespace {

struct VdbPlugin {
    VpVdbRead read = nullptr;
    VpVdbWrite write = nullptr;
    VpVdbFree free = nullptr;
};

const VdbPlugin &vdb(const std::string &why) {
    static VdbPlugin p;
    if (p.read) return p;
    const std::vector<void *> f =
        load_plugin("vpgmm-vdb.so", {"vp_vdb_read", "vp_vdb_write", "vp_vdb_free"}, why, "OpenVDB");
    p.read = reinterpret_cast<VpVdbRead>(f[0]);
    p.write = reinterpret_cast<VpVdbWrite>(f[1]);
    p.free = reinterpret_cast<VpVdbFree>(f[2]);
    return p;
}

// The plugin writes a read's voxels straight into the VoxelGrid's vector.
float *voxel_room(void *ctx, size_t n) {
    auto *v = static_cast<std::vector<float> *>(ctx);
    try {
        v->resize(n);
    } catch (const std::bad_alloc &) {
        return nullptr;
    }
    return v->data();
}

}  // namespace

VoxelGrid read_vdb_grid(const std::string &path, const std::string &grid) {
    const VdbPlugin &p = vdb(path);
    VpVdbGrid g{};
    VoxelGrid out;
    char err[4096] = "";
    if (p.read(path.c_str(), grid.c_str(), &g, voxel_room, &out.values, err, sizeof err)) fail("%s", err);
    for (int a = 0; a < 3; ++a) out.lo[a] = g.lo[a], out.dims[a] = g.dims[a];
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) out.index_to_world[c][r] = g.index_to_world[4 * c + r];
    if (out.values.size() != out.size())
        fail("%s: grid \"%s\": the plugin's voxels do not match its box", path.c_str(), grid.c_str());
    return out;
}

std::string vdb_grid_bytes(const std::string &grid, const VoxelGrid &in, bool as_double, int spread) {
    const VdbPlugin &p = vdb("writing grid \"" + grid + "\"");
    if (in.values.size() != in.size()) fail("grid \"%s\": its values do not match its size", grid.c_str());
    VpVdbGrid g{};
    for (int a = 0; a < 3; ++a) g.lo[a] = in.lo[a], g.dims[a] = in.dims[a];
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) g.index_to_world[4 * c + r] = in.index_to_world[c][r];
    g.values = const_cast<float *>(in.values.data());
    char *bytes = nullptr;
    size_t n = 0;
    char err[4096] = "";
    if (p.write(grid.c_str(), &g, as_double ? 1 : 0, spread, &bytes, &n, err, sizeof err)) fail("%s", err);
    const std::unique_ptr<char, VpVdbFree> hold(bytes, p.free);
    return std::string(bytes, n);
}

}  // namespace vp
