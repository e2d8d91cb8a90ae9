#include "util/linalg.h"

#include <algorithm>
#include <cmath>

namespace vp {

Sym3 Sym3::from_mat(const dmat3 &m) {
    // glm is column-major: m[col][row].
    return {m[0][0], 0.5 * (m[1][0] + m[0][1]), 0.5 * (m[2][0] + m[0][2]),
            m[1][1], 0.5 * (m[2][1] + m[1][2]), m[2][2]};
}

dmat3 Sym3::mat() const { return dmat3(xx, xy, xz, xy, yy, yz, xz, yz, zz); }

double Sym3::det() const {
    return xx * (yy * zz - yz * yz) - xy * (xy * zz - yz * xz) + xz * (xy * yz - yy * xz);
}

Cholesky::Cholesky(const Sym3 &s) {
    double d0 = s.xx;
    if (!(d0 > 0) || !std::isfinite(d0)) return;
    l00 = std::sqrt(d0);
    l10 = s.xy / l00;
    l20 = s.xz / l00;
    double d1 = s.yy - l10 * l10;
    if (!(d1 > 0) || !std::isfinite(d1)) return;
    l11 = std::sqrt(d1);
    l21 = (s.yz - l20 * l10) / l11;
    double d2 = s.zz - l20 * l20 - l21 * l21;
    if (!(d2 > 0) || !std::isfinite(d2)) return;
    l22 = std::sqrt(d2);
    ok = true;
}

double Cholesky::log_det() const { return 2.0 * (std::log(l00) + std::log(l11) + std::log(l22)); }

glm::dvec3 Cholesky::solve_lower(const glm::dvec3 &b) const {
    double y0 = b.x / l00;
    double y1 = (b.y - l10 * y0) / l11;
    double y2 = (b.z - l20 * y0 - l21 * y1) / l22;
    return {y0, y1, y2};
}

double Cholesky::mahalanobis2(const glm::dvec3 &d) const {
    glm::dvec3 y = solve_lower(d);
    return glm::dot(y, y);
}

Sym3 Cholesky::inverse() const {
    // S⁻¹ = L⁻ᵀ L⁻¹; invert the triangle first.
    double i00 = 1 / l00, i11 = 1 / l11, i22 = 1 / l22;
    double i10 = -l10 * i00 * i11;
    double i21 = -l21 * i11 * i22;
    double i20 = -(l20 * i00 + l21 * i10) * i22;
    // M = L⁻¹ (lower): rows (i00), (i10 i11), (i20 i21 i22); S⁻¹ = Mᵀ M.
    Sym3 r;
    r.xx = i00 * i00 + i10 * i10 + i20 * i20;
    r.xy = i10 * i11 + i20 * i21;
    r.xz = i20 * i22;
    r.yy = i11 * i11 + i21 * i21;
    r.yz = i21 * i22;
    r.zz = i22 * i22;
    return r;
}

bool is_positive_definite(const Sym3 &s) { return Cholesky(s).ok; }

Eigen3::Eigen3(const Sym3 &s) {
    double a[3][3] = {{s.xx, s.xy, s.xz}, {s.xy, s.yy, s.yz}, {s.xz, s.yz, s.zz}};
    double v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    for (int sweep = 0; sweep < 50; ++sweep) {
        double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if (off <= 1e-30 * diag || off == 0) break;
        for (int p = 0; p < 2; ++p)
            for (int q = p + 1; q < 3; ++q) {
                if (a[p][q] == 0) continue;
                double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
                double t = (theta >= 0 ? 1 : -1) / (std::fabs(theta) + std::sqrt(theta * theta + 1));
                double c = 1 / std::sqrt(t * t + 1), sn = t * c;
                for (int k = 0; k < 3; ++k) {  // A <- A J
                    double akp = a[k][p], akq = a[k][q];
                    a[k][p] = c * akp - sn * akq;
                    a[k][q] = sn * akp + c * akq;
                }
                for (int k = 0; k < 3; ++k) {  // A <- Jᵀ A
                    double apk = a[p][k], aqk = a[q][k];
                    a[p][k] = c * apk - sn * aqk;
                    a[q][k] = sn * apk + c * aqk;
                }
                for (int k = 0; k < 3; ++k) {
                    double vkp = v[k][p], vkq = v[k][q];
                    v[k][p] = c * vkp - sn * vkq;
                    v[k][q] = sn * vkp + c * vkq;
                }
            }
    }
    int idx[3] = {0, 1, 2};
    std::sort(idx, idx + 3, [&](int i, int j) { return a[i][i] < a[j][j]; });
    for (int c = 0; c < 3; ++c) {
        values[c] = a[idx[c]][idx[c]];
        for (int r = 0; r < 3; ++r) vectors[c][r] = v[r][idx[c]];
    }
    if (glm::determinant(vectors) < 0) vectors[0] = -vectors[0];
}

glm::dvec4 quaternion_from_rotation(const dmat3 &m) {
    // m[col][row]; R(r,c) = m[c][r].
    auto R = [&](int r, int c) { return m[c][r]; };
    double tr = R(0, 0) + R(1, 1) + R(2, 2);
    glm::dvec4 q;  // w x y z
    if (tr > 0) {
        double s = std::sqrt(tr + 1.0) * 2;
        q = {0.25 * s, (R(2, 1) - R(1, 2)) / s, (R(0, 2) - R(2, 0)) / s, (R(1, 0) - R(0, 1)) / s};
    } else if (R(0, 0) > R(1, 1) && R(0, 0) > R(2, 2)) {
        double s = std::sqrt(1.0 + R(0, 0) - R(1, 1) - R(2, 2)) * 2;
        q = {(R(2, 1) - R(1, 2)) / s, 0.25 * s, (R(0, 1) + R(1, 0)) / s, (R(0, 2) + R(2, 0)) / s};
    } else if (R(1, 1) > R(2, 2)) {
        double s = std::sqrt(1.0 + R(1, 1) - R(0, 0) - R(2, 2)) * 2;
        q = {(R(0, 2) - R(2, 0)) / s, (R(0, 1) + R(1, 0)) / s, 0.25 * s, (R(1, 2) + R(2, 1)) / s};
    } else {
        double s = std::sqrt(1.0 + R(2, 2) - R(0, 0) - R(1, 1)) * 2;
        q = {(R(1, 0) - R(0, 1)) / s, (R(0, 2) + R(2, 0)) / s, (R(1, 2) + R(2, 1)) / s, 0.25 * s};
    }
    return q / glm::length(q);
}

}  // namespace vp
