// The density of a grid medium (docs/method.md §20): a dense voxel grid (io/vdb_grid.h) with
// trilinear lookup, placed in the scene by an affine transform, and a coarse majorant grid
// (the max and min density over each block of kBlock^3 lattice cells) traversed by 3D-DDA.
// The tracers and renderers see the medium only through this class:
//  * photon tracing and path tracing: delta tracking against the block majorants (blocks()),
//    so empty blocks cost one DDA step and thin ones few null collisions;
//  * eye and shadow rays: piecewise-constant extinction (pieces()): a block whose min equals
//    its max (empty or constant) is one piece of that exact value; in the others each crossing
//    of piece_cells()^3 lattice cells (2 by default) is a piece of its mean density (exact
//    integral, mean_density()); equal neighbouring pieces are merged.
// Outside the grid's box the density is 0.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "io/vdb_grid.h"
#include "util/linalg.h"

namespace vp {

class DensityGrid {
public:
    static constexpr int kBlock = 8;  // lattice cells per majorant block along each axis
    static constexpr int kDefaultPieceCells = 2;

    // object_to_world places the grid's world (as the file gives it) in the scene. Throws
    // Error when a dimension is 1 (no cell to interpolate in) after padding.
    DensityGrid(const VoxelGrid &g, const glm::dmat4 &object_to_world, const std::string &what);

    bool empty() const { return !(max_ > 0); }
    double max_density() const { return max_; }
    // The world-space axis-aligned box around the grid's domain.
    void bounds(glm::dvec3 &lo, glm::dvec3 &hi) const;
    // Trilinear density at a world point (0 outside).
    double density(const glm::dvec3 &p) const;

    // A crossing of one majorant block by the ray o + t d, t in [t0, t1].
    struct Block {
        double t0, t1;
        float lo, hi;  // min and max density over the block
        size_t index;  // the block's, as mark_blocks() numbers its flags
    };
    // Calls f(block) for each block that the ray crosses within [tmin, tmax], in order, until
    // f returns false. d need not be unit: t is the ray's own parameter.
    template <class F>
    void blocks(const glm::dvec3 &o, const glm::dvec3 &d, double tmin, double tmax, F &&f) const {
        walk(o, d, tmin, tmax, kBlock, [&](double t0, double t1, const glm::ivec3 &c) {
            const size_t b = (size_t(c.z) * size_t(nb_.y) + size_t(c.y)) * size_t(nb_.x) + size_t(c.x);
            return f(Block{t0, t1, bmin_[b], bmax_[b], b});
        });
    }
    size_t block_count() const { return bmin_.size(); }
    // Sets flag[b] (block_count() flags) for every block b that may hold a point within
    // `pad` scene units of the world-space box [lo, hi]: an over-estimate by a lattice cell.
    void mark_blocks(const glm::dvec3 &lo, const glm::dvec3 &hi, double pad,
                     std::vector<uint8_t> &flag) const;
    // ∫ density along o + t d over [t0, t1] (d unit for a length in scene units): Simpson's
    // rule per lattice cell crossed, exact for the trilinear density.
    double optical_depth(const glm::dvec3 &o, const glm::dvec3 &d, double t0, double t1) const;
    // optical_depth / (t1 - t0), but exactly the common value where every sampled density is
    // the same (a constant region inside a block that is not constant): so a
    // constant grid gives one piece of exactly its density, as a homogeneous medium does.
    double mean_density(const glm::dvec3 &o, const glm::dvec3 &d, double t0, double t1) const;
    // The piecewise-constant density along the ray over [tmin, tmax] (see above): calls
    // f(t0, t1, density) per piece, in order, skipping pieces of zero density.
    template <class F>
    void pieces(const glm::dvec3 &o, const glm::dvec3 &d, double tmin, double tmax, F &&f) const {
        double ps = 0, pe = 0, pv = 0;  // the pending piece
        bool pending = false;
        const auto add = [&](double t0, double t1, double v) {
            if (pending && v == pv && t0 == pe) {
                pe = t1;
                return;
            }
            if (pending && pv > 0) f(ps, pe, pv);
            ps = t0, pe = t1, pv = v, pending = true;
        };
        blocks(o, d, tmin, tmax, [&](const Block &b) {
            if (!(b.t1 > b.t0)) return true;
            if (b.hi <= 0 || b.lo == b.hi) {
                add(b.t0, b.t1, double(b.hi));
            } else if (piece_cells_ >= kBlock) {
                add(b.t0, b.t1, mean_density(o, d, b.t0, b.t1));
            } else {
                walk(o, d, b.t0, b.t1, piece_cells_, [&](double t0, double t1, const glm::ivec3 &) {
                    add(t0, t1, mean_density(o, d, t0, t1));
                    return true;
                });
            }
            return true;
        });
        if (pending && pv > 0) f(ps, pe, pv);
    }
    // Lattice cells per piece inside blocks that are not constant (a divisor of kBlock).
    int piece_cells() const { return piece_cells_; }
    void set_piece_cells(int n);
    // The integral of density over [0, dist] along unit d as the pieces give it.
    double piecewise_depth(const glm::dvec3 &o, const glm::dvec3 &d, double dist) const {
        double tau = 0;
        pieces(o, d, 0.0, dist, [&](double t0, double t1, double v) { tau += v * (t1 - t0); });
        return tau;
    }

private:
    // DDA over the lattice cells grouped `cell` to a side, in the grid's local coordinates
    // (index space shifted so the first lattice point is 0): f(t0, t1, cell index).
    template <class F>
    void walk(const glm::dvec3 &o, const glm::dvec3 &d, double tmin, double tmax, int cell, F &&f) const;
    double local_density(const glm::dvec3 &u) const;
    glm::dvec3 to_local(const glm::dvec3 &p) const {
        return glm::dvec3(world_to_local_ * glm::dvec4(p, 1.0));
    }
    glm::dvec3 dir_local(const glm::dvec3 &d) const { return glm::dmat3(world_to_local_) * d; }

    glm::ivec3 n_{0};   // lattice points per axis
    glm::ivec3 nb_{0};  // blocks per axis
    std::vector<float> v_;
    std::vector<float> bmin_, bmax_;
    double max_ = 0;
    int piece_cells_ = kDefaultPieceCells;
    glm::dmat4 local_to_world_{1.0}, world_to_local_{1.0};
};

template <class F>
void DensityGrid::walk(const glm::dvec3 &ow, const glm::dvec3 &dw, double tmin, double tmax, int cell,
                       F &&f) const {
    if (empty() || !(tmax > tmin)) return;
    const glm::dvec3 o = to_local(ow), d = dir_local(dw);
    const glm::dvec3 hi = glm::dvec3(n_ - 1);
    double ta = tmin, tb = tmax;
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0) {
            if (o[a] < 0 || o[a] > hi[a]) return;
            continue;
        }
        double t0 = (0 - o[a]) / d[a], t1 = (hi[a] - o[a]) / d[a];
        if (t0 > t1) std::swap(t0, t1);
        ta = std::max(ta, t0);
        tb = std::min(tb, t1);
    }
    if (!(tb > ta)) return;
    const glm::ivec3 nc = (n_ - 2) / cell + 1;  // cells per axis (n - 1 lattice cells, grouped)
    // The cell of the crossing's midpoint step: the entry point itself lies on a face.
    const glm::dvec3 pa = o + ta * d;
    glm::ivec3 c(0), step(0);  // (set below; g++ 12 cannot see it through the branches)
    glm::dvec3 tnext, tdelta;
    for (int a = 0; a < 3; ++a) {
        c[a] = std::clamp(int(std::floor(pa[a] / cell)), 0, nc[a] - 1);
        if (d[a] > 0) {
            step[a] = 1;
            tnext[a] = ((c[a] + 1) * double(cell) - o[a]) / d[a];
            tdelta[a] = cell / d[a];
        } else if (d[a] < 0) {
            step[a] = -1;
            tnext[a] = (c[a] * double(cell) - o[a]) / d[a];
            tdelta[a] = -cell / d[a];
        } else {
            step[a] = 0;
            tnext[a] = tdelta[a] = HUGE_VAL;
        }
    }
    double t = ta;
    for (;;) {
        const int a = tnext.x < tnext.y ? (tnext.x < tnext.z ? 0 : 2) : (tnext.y < tnext.z ? 1 : 2);
        const double te = std::min(tnext[a], tb);
        if (te > t && !f(t, te, c)) return;
        if (te >= tb) return;
        t = std::max(t, te);
        c[a] += step[a];
        if (c[a] < 0 || c[a] >= nc[a]) return;
        tnext[a] += tdelta[a];
    }
}

}  // namespace vp
