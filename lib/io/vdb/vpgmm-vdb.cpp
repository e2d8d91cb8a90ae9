// vpgmm-vdb.so: the only code that links OpenVDB (see io/vdb_plugin.h for why). It is built
// with util/error.cpp, and its C functions turn the Error of a bad file into the message the
// loader (io/vdb_grid.cpp) throws again.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

// OpenVDB's templates keep default visibility (the rest of the plugin is built hidden): with
// them hidden, its grid registry's statics split in two and openvdb::initialize() crashes.
#pragma GCC visibility push(default)
#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>
#pragma GCC visibility pop

#include "io/vdb_grid.h"
#include "io/vdb_plugin.h"
#include "util/error.h"

namespace vp {

namespace {

void init_vdb() {
    // Thread-safe and idempotent (a static registry behind a mutex).
    openvdb::initialize();
}

bool bad_value(float v) { return !std::isfinite(v) || v < 0; }

}  // namespace

// The grid's box and transform in the returned VoxelGrid, its values in the memory that
// values(ctx, n) hands out (the loader's own vector: the grid is never copied in between).
VoxelGrid read_grid(const std::string &path, const std::string &name, VpVdbValues values, void *ctx) {
    init_vdb();
    {
        std::ifstream probe(path, std::ios::binary);
        if (!probe) fail("%s: cannot open the grid file", path.c_str());
    }
    const char *gn = name.c_str(), *fp = path.c_str();
    openvdb::io::File file(path);
    try {
        file.open(false);  // no delayed loading: the whole grid is copied below anyway
    } catch (const std::exception &e) {
        fail("%s: not a readable OpenVDB file (%s)", fp, e.what());
    }
    openvdb::GridBase::Ptr base;
    try {
        if (!file.hasGrid(name)) {
            std::string names;
            for (auto it = file.beginName(); it != file.endName(); ++it)
                names += (names.empty() ? "" : ", ") + std::string("\"") + it.gridName() + "\"";
            fail("%s: has no grid \"%s\" (grids: %s)", fp, gn, names.empty() ? "none" : names.c_str());
        }
        base = file.readGrid(name);
        file.close();
    } catch (const Error &) {
        throw;
    } catch (const std::exception &e) {
        fail("%s: grid \"%s\" cannot be read (%s)", fp, gn, e.what());
    }
    openvdb::FloatGrid::Ptr g = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
    if (!g)
        fail("%s: grid \"%s\" holds %s values, not float (a density grid is a float grid)", fp, gn,
             base->valueType().c_str());
    const openvdb::math::Transform &xf = g->transform();
    if (!xf.isLinear()) fail("%s: grid \"%s\" has a non-affine (frustum) transform", fp, gn);
    const openvdb::Mat4d m = xf.baseMap()->getAffineMap()->getMat4();
    VoxelGrid out;
    // OpenVDB multiplies row vectors (p' = p M), glm column vectors: the same numbers.
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) out.index_to_world[r][c] = m(r, c);
    const double det = glm::determinant(glm::dmat3(out.index_to_world));
    if (!std::isfinite(det) || std::fabs(det) < 1e-300)
        fail("%s: grid \"%s\" has a singular or non-finite transform", fp, gn);
    if (bad_value(g->background()))
        fail("%s: grid \"%s\" has background value %g: densities must be finite and >= 0", fp, gn,
             double(g->background()));
    for (auto it = g->cbeginValueOn(); it; ++it)
        if (bad_value(*it)) {
            const openvdb::Coord c = it.getCoord();
            fail("%s: grid \"%s\" has value %g at voxel (%d, %d, %d): densities must be finite and >= 0", fp,
                 gn, double(*it), c.x(), c.y(), c.z());
        }
    const openvdb::CoordBBox bb = g->evalActiveVoxelBoundingBox();
    if (bb.empty()) return out;
    const openvdb::Coord lo = bb.min().offsetBy(-1), hi = bb.max().offsetBy(1);
    const uint64_t nx = uint64_t(int64_t(hi.x()) - lo.x() + 1), ny = uint64_t(int64_t(hi.y()) - lo.y() + 1),
                   nz = uint64_t(int64_t(hi.z()) - lo.z() + 1);
    if (nx > kMaxGridVoxels || ny > kMaxGridVoxels || nz > kMaxGridVoxels || nx * ny > kMaxGridVoxels ||
        nx * ny * nz > kMaxGridVoxels)
        fail(
            "%s: grid \"%s\" spans %llu x %llu x %llu voxels (its active box padded by one), more than the "
            "%llu a grid may have",
            fp, gn, (unsigned long long)nx, (unsigned long long)ny, (unsigned long long)nz,
            (unsigned long long)kMaxGridVoxels);
    out.lo = glm::ivec3(lo.x(), lo.y(), lo.z());
    out.dims = glm::ivec3(int(nx), int(ny), int(nz));
    float *dst = values(ctx, size_t(nx * ny * nz));
    if (!dst)
        fail("%s: grid \"%s\": out of memory for %llu voxels", fp, gn, (unsigned long long)(nx * ny * nz));
    auto acc = g->getConstAccessor();
    size_t i = 0;
    for (int z = lo.z(); z <= hi.z(); ++z)
        for (int y = lo.y(); y <= hi.y(); ++y)
            for (int x = lo.x(); x <= hi.x(); ++x) {
                // Inactive voxels inside the box may hold any value: take them as background.
                const openvdb::Coord c(x, y, z);
                float v = 0;
                dst[i++] = acc.probeValue(c, v) ? v : g->background();
            }
    return out;
}

namespace {

template <class GridT>
typename GridT::Ptr make_grid(const std::string &name, const VoxelGrid &in, int spread) {
    typename GridT::Ptr g = GridT::create(0);
    g->setName(name);
    g->setGridClass(openvdb::GRID_FOG_VOLUME);
    openvdb::Mat4d m;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m(r, c) = in.index_to_world[r][c];
    g->setTransform(openvdb::math::Transform::createLinearTransform(m));
    auto acc = g->getAccessor();
    for (int k = 0; k < in.dims.z; ++k)
        for (int j = 0; j < in.dims.y; ++j)
            for (int i = 0; i < in.dims.x; ++i) {
                const float v = in.at(i, j, k);
                if (v != 0 || std::isnan(v))
                    acc.setValue(
                        openvdb::Coord(in.lo.x + spread * i, in.lo.y + spread * j, in.lo.z + spread * k),
                        typename GridT::ValueType(v));
            }
    return g;
}

}  // namespace

std::string grid_bytes(const std::string &name, const VoxelGrid &in, bool as_double, int spread) {
    init_vdb();
    openvdb::GridCPtrVec grids;
    if (as_double)
        grids.push_back(make_grid<openvdb::DoubleGrid>(name, in, spread));
    else
        grids.push_back(make_grid<openvdb::FloatGrid>(name, in, spread));
    std::ostringstream os(std::ios::binary);
    openvdb::io::Stream(os).write(grids);
    return os.str();
}

}  // namespace vp

namespace {
int report(const std::exception &e, char *err, size_t errn) {
    if (errn) std::snprintf(err, errn, "%s", e.what());
    return 1;
}
}  // namespace

extern "C" __attribute__((visibility("default"))) int vp_vdb_read(const char *path, const char *grid,
                                                                  VpVdbGrid *out, VpVdbValues values,
                                                                  void *ctx, char *err, size_t errn) {
    try {
        vp::copy_box(vp::read_grid(path, grid, values, ctx), *out);
        out->values = nullptr;
        return 0;
    } catch (const std::exception &e) {
        return report(e, err, errn);
    }
}

extern "C" __attribute__((visibility("default"))) int vp_vdb_write(const char *grid, const VpVdbGrid *in,
                                                                   int as_double, int spread, char **bytes,
                                                                   size_t *n, char *err, size_t errn) {
    try {
        vp::VoxelGrid g;
        vp::copy_box(*in, g);
        g.values.assign(in->values, in->values + g.size());
        const std::string s = vp::grid_bytes(grid, g, as_double != 0, spread);
        *bytes = static_cast<char *>(std::malloc(std::max<size_t>(1, s.size())));
        if (!*bytes) vp::fail("out of memory for the bytes of grid \"%s\"", grid);
        std::memcpy(*bytes, s.data(), s.size());
        *n = s.size();
        return 0;
    } catch (const std::exception &e) {
        return report(e, err, errn);
    }
}

extern "C" __attribute__((visibility("default"))) void vp_vdb_free(void *p) { std::free(p); }
