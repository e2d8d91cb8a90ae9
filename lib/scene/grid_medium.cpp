#include "scene/grid_medium.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "scene/medium.h"
#include "util/error.h"

namespace vp {

DensityGrid::DensityGrid(const VoxelGrid &g, const glm::dmat4 &object_to_world, const std::string &what) {
    if (g.size() == 0) return;  // no active voxel: an empty medium
    if (g.dims.x < 2 || g.dims.y < 2 || g.dims.z < 2)
        fail("%s: the grid is %d x %d x %d voxels: it needs at least 2 along each axis", what.c_str(),
             g.dims.x, g.dims.y, g.dims.z);
    if (g.values.size() != g.size()) fail("%s: the grid's values do not match its size", what.c_str());
    n_ = g.dims;
    v_ = g.values;
    // Local coordinates: index space with the first lattice point at 0.
    local_to_world_ = object_to_world * g.index_to_world * glm::translate(glm::dmat4(1.0), glm::dvec3(g.lo));
    world_to_local_ = glm::inverse(local_to_world_);
    nb_ = (n_ - 2) / kBlock + 1;
    const size_t nblocks = size_t(nb_.x) * size_t(nb_.y) * size_t(nb_.z);
    bmin_.assign(nblocks, HUGE_VALF);
    bmax_.assign(nblocks, 0.f);
    // A lattice point on a block face bounds the trilinear density of the blocks on both sides.
    for (int k = 0; k < n_.z; ++k)
        for (int j = 0; j < n_.y; ++j)
            for (int i = 0; i < n_.x; ++i) {
                const float v = g.at(i, j, k);
                max_ = std::max(max_, double(v));
                const int i0 = std::min(std::max(i - 1, 0) / kBlock, nb_.x - 1),
                          i1 = std::min(i / kBlock, nb_.x - 1);
                const int j0 = std::min(std::max(j - 1, 0) / kBlock, nb_.y - 1),
                          j1 = std::min(j / kBlock, nb_.y - 1);
                const int k0 = std::min(std::max(k - 1, 0) / kBlock, nb_.z - 1),
                          k1 = std::min(k / kBlock, nb_.z - 1);
                for (int bk = k0; bk <= k1; ++bk)
                    for (int bj = j0; bj <= j1; ++bj)
                        for (int bi = i0; bi <= i1; ++bi) {
                            const size_t b =
                                (size_t(bk) * size_t(nb_.y) + size_t(bj)) * size_t(nb_.x) + size_t(bi);
                            bmin_[b] = std::min(bmin_[b], v);
                            bmax_[b] = std::max(bmax_[b], v);
                        }
            }
}

void DensityGrid::bounds(glm::dvec3 &lo, glm::dvec3 &hi) const {
    lo = glm::dvec3(HUGE_VAL);
    hi = glm::dvec3(-HUGE_VAL);
    const glm::dvec3 e = glm::dvec3(glm::max(n_ - 1, glm::ivec3(0)));
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 p(c & 1 ? e.x : 0, c & 2 ? e.y : 0, c & 4 ? e.z : 0);
        const glm::dvec3 w = glm::dvec3(local_to_world_ * glm::dvec4(p, 1.0));
        lo = glm::min(lo, w);
        hi = glm::max(hi, w);
    }
}

void DensityGrid::mark_blocks(const glm::dvec3 &lo, const glm::dvec3 &hi, double pad,
                              std::vector<uint8_t> &flag) const {
    if (empty()) return;
    glm::dvec3 ulo(HUGE_VAL), uhi(-HUGE_VAL);
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 p(c & 1 ? hi.x + pad : lo.x - pad, c & 2 ? hi.y + pad : lo.y - pad,
                           c & 4 ? hi.z + pad : lo.z - pad);
        const glm::dvec3 u = to_local(p);
        ulo = glm::min(ulo, u);
        uhi = glm::max(uhi, u);
    }
    glm::ivec3 b0, b1;
    for (int a = 0; a < 3; ++a) {
        // The lattice cell of padding covers the rounding of the transform and of the walk.
        const double l = ulo[a] - 1, h = uhi[a] + 1;
        if (!(h >= 0 && l <= n_[a] - 1)) return;  // outside the grid (or NaN): no block
        b0[a] = std::clamp(int(std::floor(std::max(l, 0.0) / kBlock)), 0, nb_[a] - 1);
        b1[a] = std::clamp(int(std::floor(std::min(h, double(n_[a] - 1)) / kBlock)), 0, nb_[a] - 1);
    }
    for (int k = b0.z; k <= b1.z; ++k)
        for (int j = b0.y; j <= b1.y; ++j)
            for (int i = b0.x; i <= b1.x; ++i)
                flag[(size_t(k) * size_t(nb_.y) + size_t(j)) * size_t(nb_.x) + size_t(i)] = 1;
}

double DensityGrid::local_density(const glm::dvec3 &u) const {
    const glm::dvec3 hi = glm::dvec3(n_ - 1);
    if (!(u.x >= 0 && u.y >= 0 && u.z >= 0 && u.x <= hi.x && u.y <= hi.y && u.z <= hi.z)) return 0.0;
    const int i = std::min(int(u.x), n_.x - 2), j = std::min(int(u.y), n_.y - 2),
              k = std::min(int(u.z), n_.z - 2);
    const double fx = u.x - i, fy = u.y - j, fz = u.z - k;
    const size_t sx = 1, sy = size_t(n_.x), sz = size_t(n_.x) * size_t(n_.y);
    const float *p = &v_[size_t(k) * sz + size_t(j) * sy + size_t(i)];
    // a + f (b - a): equal corners give exactly their value (a constant grid is constant).
    const auto lerp = [](double a, double b, double f) { return a + f * (b - a); };
    const double c00 = lerp(p[0], p[sx], fx), c10 = lerp(p[sy], p[sy + sx], fx);
    const double c01 = lerp(p[sz], p[sz + sx], fx), c11 = lerp(p[sz + sy], p[sz + sy + sx], fx);
    return lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz);
}

double DensityGrid::density(const glm::dvec3 &p) const { return empty() ? 0.0 : local_density(to_local(p)); }

void DensityGrid::set_piece_cells(int n) {
    if (n < 1 || kBlock % n != 0)
        fail("the cells per piece of a grid medium must divide %d (got %d)", kBlock, n);
    piece_cells_ = n;
}

double DensityGrid::optical_depth(const glm::dvec3 &o, const glm::dvec3 &d, double t0, double t1) const {
    double tau = 0;
    // Along a line the trilinear density is a cubic within each cell: Simpson's rule is exact.
    double fa = -1;
    walk(o, d, t0, t1, 1, [&](double a, double b, const glm::ivec3 &) {
        if (fa < 0) fa = density(o + a * d);
        const double fb = density(o + b * d);
        tau += (b - a) / 6 * (fa + 4 * density(o + 0.5 * (a + b) * d) + fb);
        fa = fb;
        return true;
    });
    return tau;
}

double DensityGrid::mean_density(const glm::dvec3 &o, const glm::dvec3 &d, double t0, double t1) const {
    double tau = 0, first = -1;
    bool same = true;
    double fa = -1;
    walk(o, d, t0, t1, 1, [&](double a, double b, const glm::ivec3 &) {
        if (fa < 0) fa = first = density(o + a * d);
        const double fm = density(o + 0.5 * (a + b) * d), fb = density(o + b * d);
        same = same && fm == first && fb == first;
        tau += (b - a) / 6 * (fa + 4 * fm + fb);
        fa = fb;
        return true;
    });
    return same && first >= 0 ? first : tau / (t1 - t0);
}

double delta_track(const Medium &m, const glm::dvec3 &o, const glm::dvec3 &d, double tmax, Rgb &beta,
                   Rng &rng) {
    const auto surface = [&] { return tmax; };
    return delta_track_lazy(m, o, d, nullptr, surface, beta, rng);
}

}  // namespace vp
