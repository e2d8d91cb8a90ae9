#include "io/vdb_grid.h"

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

// Loaded at the first call (a failed load throws, and the next call tries again).
const VdbPlugin &vdb(const std::string &why) {
    static const VdbPlugin p = [&] {
        const std::vector<void *> f =
            load_plugin("vpgmm-vdb.so", {"vp_vdb_read", "vp_vdb_write", "vp_vdb_free"}, why, "OpenVDB");
        return VdbPlugin{reinterpret_cast<VpVdbRead>(f[0]), reinterpret_cast<VpVdbWrite>(f[1]),
                         reinterpret_cast<VpVdbFree>(f[2])};
    }();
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
    copy_box(g, out);
    if (out.values.size() != out.size())
        fail("%s: grid \"%s\": the plugin's voxels do not match its box", path.c_str(), grid.c_str());
    return out;
}

std::string vdb_grid_bytes(const std::string &grid, const VoxelGrid &in, bool as_double, int spread) {
    const VdbPlugin &p = vdb("writing grid \"" + grid + "\"");
    if (in.values.size() != in.size()) fail("grid \"%s\": its values do not match its size", grid.c_str());
    VpVdbGrid g{};
    copy_box(in, g);
    g.values = const_cast<float *>(in.values.data());
    char *bytes = nullptr;
    size_t n = 0;
    char err[4096] = "";
    if (p.write(grid.c_str(), &g, as_double ? 1 : 0, spread, &bytes, &n, err, sizeof err)) fail("%s", err);
    const std::unique_ptr<char, VpVdbFree> hold(bytes, p.free);
    return std::string(bytes, n);
}

}  // namespace vp
