// Small dense linear algebra in double precision for 3x3 symmetric matrices: what EM,
// the hierarchy, the renderers and the exporters need of a covariance.
#pragma once
#define GLM_ENABLE_EXPERIMENTAL
#include <algorithm>

#include <glm/glm.hpp>

namespace vp {

using dmat3 = glm::dmat3;
// Colour (power, radiance, albedo, extinction per channel): linear RGB. Geometry is spelled
// glm::dvec3; the two are the same type, the names say which a value is.
using Rgb = glm::dvec3;

// The largest of an RGB triple (throughput, power): what Russian roulette and radiance bounds use.
inline double max_channel(const glm::dvec3 &v) { return std::max(v.x, std::max(v.y, v.z)); }

// Upper triangle of a symmetric 3x3 matrix, in file order xx xy xz yy yz zz.
struct Sym3 {
    double xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;

    static Sym3 identity(double s = 1.0) { return {s, 0, 0, s, 0, s}; }
    static Sym3 outer(const glm::dvec3 &a) {
        return {a.x * a.x, a.x * a.y, a.x * a.z, a.y * a.y, a.y * a.z, a.z * a.z};
    }
    static Sym3 from_mat(const dmat3 &m);  // symmetrises
    dmat3 mat() const;
    double trace() const { return xx + yy + zz; }
    double det() const;
    glm::dvec3 mul(const glm::dvec3 &v) const {
        return {xx * v.x + xy * v.y + xz * v.z, xy * v.x + yy * v.y + yz * v.z,
                xz * v.x + yz * v.y + zz * v.z};
    }
    double quad(const glm::dvec3 &v) const { return glm::dot(v, mul(v)); }  // vᵀ S v
    Sym3 operator+(const Sym3 &o) const {
        return {xx + o.xx, xy + o.xy, xz + o.xz, yy + o.yy, yz + o.yz, zz + o.zz};
    }
    Sym3 operator-(const Sym3 &o) const { return *this + o * -1.0; }
    Sym3 operator*(double s) const { return {xx * s, xy * s, xz * s, yy * s, yz * s, zz * s}; }
    Sym3 &operator+=(const Sym3 &o) { return *this = *this + o; }
    const double *data() const { return &xx; }
    double *data() { return &xx; }
};

// Lower-triangular Cholesky factor L with S = L Lᵀ. ok is false unless S is positive definite
// (every pivot > 0 and finite).
struct Cholesky {
    bool ok = false;
    double l00 = 0, l10 = 0, l11 = 0, l20 = 0, l21 = 0, l22 = 0;
    explicit Cholesky(const Sym3 &s);
    double log_det() const;                             // log|S|
    glm::dvec3 solve_lower(const glm::dvec3 &b) const;  // L⁻¹ b
    double mahalanobis2(const glm::dvec3 &d) const;     // dᵀ S⁻¹ d
    Sym3 inverse() const;
};

// Symmetric eigen-decomposition by cyclic Jacobi: S = V diag(values) Vᵀ, values ascending,
// columns of V orthonormal with det V = +1.
struct Eigen3 {
    glm::dvec3 values;
    dmat3 vectors;
    explicit Eigen3(const Sym3 &s);
};

bool is_positive_definite(const Sym3 &s);

// Unit quaternion (w, x, y, z) of a proper rotation matrix (Shepperd's method).
glm::dvec4 quaternion_from_rotation(const dmat3 &r);

}  // namespace vp
