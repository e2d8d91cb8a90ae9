// Writes procedural density grids as OpenVDB files (through io/vdb_grid): the smoke plume of
// examples/smoke and the fixtures of the grid-medium tests.
//   make-smoke OUT.vdb [--kind plume|constant|slabs|ramp|zero|negative|nan|double] [--res N]
//              [--extent E] [--value V] [--value2 V2] [--grid NAME] [--seed S]
// The voxel centres of an N^3 grid fill the cube [-E/2, E/2]^3 at spacing E/N (the reader's
// one-voxel padding lets the density fall to 0 over the half voxel beyond).
#include <cmath>
#include <cstdint>

#include "cli/tool.h"
#include "io/stream.h"
#include "io/vdb_grid.h"
#include "util/error.h"

using namespace vp;

namespace {

uint64_t hash3(int x, int y, int z, uint64_t seed) {
    uint64_t h = seed * 0x9E3779B97F4A7C15ull;
    for (int v : {x, y, z}) {
        h ^= uint64_t(uint32_t(v)) + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
        h *= 0xBF58476D1CE4E5B9ull;
        h ^= h >> 31;
    }
    return h;
}

// Smooth value noise in [0, 1] at lattice spacing 1.
double value_noise(const glm::dvec3 &p, uint64_t seed) {
    const glm::dvec3 f = glm::floor(p), t = p - f;
    const glm::dvec3 s = t * t * (3.0 - 2.0 * t);
    double acc = 0;
    for (int c = 0; c < 8; ++c) {
        const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
        const double v = double(hash3(int(f.x) + dx, int(f.y) + dy, int(f.z) + dz, seed) >> 11) * 0x1.0p-53;
        acc += v * (dx ? s.x : 1 - s.x) * (dy ? s.y : 1 - s.y) * (dz ? s.z : 1 - s.z);
    }
    return acc;
}

// A rising plume in [-1, 1]^3: a column widening and thinning with height, bent a little,
// with two octaves of noise eating its edge.
double plume(const glm::dvec3 &p, uint64_t seed) {
    const double h = 0.5 * (p.y + 1);  // 0 at the bottom, 1 at the top
    if (h < 0.02 || h > 0.98) return 0;
    const glm::dvec3 axis(0.18 * std::sin(3.0 * h), p.y, 0.12 * std::sin(2.0 * h + 1));
    const double r = 0.08 + 0.42 * h;
    const double q = glm::length(glm::dvec2(p.x - axis.x, p.z - axis.z)) / r;
    const double n = 0.65 * value_noise(4.0 * p, seed) + 0.35 * value_noise(9.0 * p, seed + 1);
    const double d = (1.0 - q * q) + 0.9 * (n - 0.5);
    return d > 0 ? std::min(1.0, d) * (1.15 - 0.75 * h) : 0.0;
}

}  // namespace

int main(int argc, char **argv) {
    return run_tool("make-smoke", argc, argv, [&]() {
        Cli cli("make-smoke", "Write a procedural density grid (OpenVDB float grid).");
        std::string out, kind = "plume", grid = "density";
        int res = 64;
        double extent = 2, value = 1, value2 = 3;
        cli.add_seed(1);
        auto &app = cli.app();
        app.add_option("output", out, ".vdb file to write")->required();
        app.add_option("--kind", kind,
                       "plume, constant, slabs (value for x < 0, value2 beyond), ramp (value at +x), "
                       "zero, negative, nan, double (a double grid)");
        app.add_option("--res", res, "Voxels along each axis")->check(CLI::Range(2, 1024));
        app.add_option("--extent", extent, "Edge of the cube the voxel centres fill")
            ->check(CLI::PositiveNumber);
        app.add_option("--value", value, "Density (constant, slabs, ramp)");
        app.add_option("--value2", value2, "Second slab's density");
        app.add_option("--grid", grid, "Grid name");
        cli.parse(argc, argv);
        refuse_aliasing({}, {out});
        VoxelGrid g;
        g.dims = glm::ivec3(res);
        const double h = extent / res;
        g.index_to_world = glm::dmat4(h);
        g.index_to_world[3] = glm::dvec4(glm::dvec3(-0.5 * extent + 0.5 * h), 1.0);
        g.values.resize(g.size());
        size_t i = 0;
        for (int z = 0; z < res; ++z)
            for (int y = 0; y < res; ++y)
                for (int x = 0; x < res; ++x) {
                    const glm::dvec3 p = (glm::dvec3(x, y, z) + 0.5) / double(res) * 2.0 - 1.0;  // [-1, 1]
                    double v = 0;
                    if (kind == "plume")
                        v = plume(p, cli.common.seed);
                    else if (kind == "constant" || kind == "double")
                        v = value;
                    else if (kind == "slabs")
                        v = x < res / 2 ? value : value2;
                    else if (kind == "ramp")
                        v = value * 0.5 * (p.x + 1);
                    else if (kind == "zero")
                        v = 0;
                    else if (kind == "negative")
                        v = x == res / 2 && y == 1 && z == 2 ? -0.5 : value;
                    else if (kind == "nan")
                        v = x == 1 && y == 2 && z == 3 ? std::nan("") : value;
                    else
                        throw UsageError("--kind: unknown kind \"" + kind + "\"");
                    g.values[i++] = float(v);
                }
        const std::string bytes = vdb_grid_bytes(grid, g, kind == "double");
        OutputFile f(out);
        f.write(bytes.data(), bytes.size());
        f.commit();
        return 0;
    });
}
