// The C interface of the OpenVDB plugin (lib/io/vdb/vpgmm-vdb.cpp, built as vpgmm-vdb.so beside
// the tools): libopenvdb resolves ~69 000 symbols at every start of a program that links it
// (~60 ms of CPU, a fifth of a small render), so no tool links it and io/vdb_grid.cpp loads the
// plugin only when a scene has a grid medium or a .vdb is written.
#pragma once
#include <cstddef>

#include "io/vdb_grid.h"

extern "C" {

// A dense grid as io/vdb_grid.h's VoxelGrid holds it: index_to_world column-major (glm's
// layout), values x fastest (written: the caller's; read: unused, see VpVdbValues).
struct VpVdbGrid {
    int lo[3], dims[3];
    double index_to_world[16];
    float *values;
};

// Room for a read's n voxel values, handed out by the caller (null: out of memory), so that
// the plugin writes them where they stay.
typedef float *(*VpVdbValues)(void *ctx, size_t n);
// read_vdb_grid's work (io/vdb_grid.h): the box and transform in *out, the values through
// values(ctx, n) (not called for a grid without active voxels); 0, or 1 with the message in err.
typedef int (*VpVdbRead)(const char *path, const char *grid, VpVdbGrid *out, VpVdbValues values, void *ctx,
                         char *err, size_t errn);
// vdb_grid_bytes' work: *bytes malloc'd (free with VpVdbFree), *n its length; 0, or 1.
typedef int (*VpVdbWrite)(const char *grid, const VpVdbGrid *in, int as_double, int spread, char **bytes,
                          size_t *n, char *err, size_t errn);
typedef void (*VpVdbFree)(void *p);
}

namespace vp {
// A grid's box and transform across the interface, both ways (the values go their own way).
inline void copy_box(const VoxelGrid &from, VpVdbGrid &to) {
    for (int a = 0; a < 3; ++a) to.lo[a] = from.lo[a], to.dims[a] = from.dims[a];
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) to.index_to_world[4 * c + r] = from.index_to_world[c][r];
}
inline void copy_box(const VpVdbGrid &from, VoxelGrid &to) {
    for (int a = 0; a < 3; ++a) to.lo[a] = from.lo[a], to.dims[a] = from.dims[a];
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) to.index_to_world[c][r] = from.index_to_world[4 * c + r];
}
}  // namespace vp
