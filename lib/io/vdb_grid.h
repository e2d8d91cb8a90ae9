// A float voxel grid read from an OpenVDB file (docs/method.md §20), as the project's own
// dense type: OpenVDB's headers cost ~15 s of compile time per file and its API would
// otherwise spread, so io/vdb/vpgmm-vdb.cpp, the plugin that io/vdb_grid.cpp loads
// (io/vdb_plugin.h), is the only file that includes them.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "util/linalg.h"

namespace vp {

// Dense grids above this many voxels (4 bytes each, 2 GiB) are refused: a simulation cache
// that large is a mistake for this renderer, and the allocation would fail obscurely.
constexpr uint64_t kMaxGridVoxels = uint64_t(1) << 29;

struct VoxelGrid {
    // The voxels [lo, lo + dims) in index space, x fastest. OpenVDB places a voxel's value at
    // its integer index coordinates, so these are the lattice points of trilinear lookup.
    glm::ivec3 lo{0}, dims{0};
    glm::dmat4 index_to_world{1.0};  // affine
    std::vector<float> values;
    uint64_t size() const { return uint64_t(dims.x) * uint64_t(dims.y) * uint64_t(dims.z); }
    float at(int i, int j, int k) const {
        return values[(size_t(k) * size_t(dims.y) + size_t(j)) * size_t(dims.x) + size_t(i)];
    }
};

// Reads the float grid `grid` of the .vdb file `path`: its active bounding box padded by one
// voxel on every side (those voxels hold the background value, so the density falls to it
// trilinearly instead of ending in a step). Throws Error, naming the file and the grid, when
// the file cannot be read, has no such grid (the message lists the grids it has), the grid
// is not a float grid, a value (active or background) is negative, NaN or infinite, the
// transform is not affine or is singular, or the box exceeds kMaxGridVoxels. A grid with no
// active voxel gives dims 0 (an empty medium).
VoxelGrid read_vdb_grid(const std::string &path, const std::string &grid);

// The bytes of a .vdb file holding g as the float grid `grid` (values equal to 0 stay
// inactive background; bad values are kept, for tests of the reader), for the tests and the
// example generator to write through OutputFile. For the tests of the reader's checks:
// as_double writes a double grid instead, and voxel (i, j, k) goes to lo + spread (i, j, k)
// (spread > 1: a sparse grid with a huge box).
std::string vdb_grid_bytes(const std::string &grid, const VoxelGrid &g, bool as_double = false,
                           int spread = 1);

}  // namespace vp
