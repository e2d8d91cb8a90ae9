// Test helpers for the splat tests: an independent reference image by brute-force quadrature
// of each pixel ray's line integral (no closed form, no shared code with the renderer), and
// image comparison. Header-only, used only by *_test.cpp.
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

#include "scene/camera.h"
#include "io/gmm_file.h"
#include "io/image.h"

namespace vp::test {

// A box of medium for the quadrature reference (none: the medium fills space).
struct TestBox {
    bool on = false;
    glm::dvec3 lo{0.0}, hi{0.0};
};

// The ray's parameter interval inside the box, t >= 0 (its own slab clipping); false if none.
inline bool inside_interval(const Ray &ray, const TestBox &box, double &a, double &b) {
    a = 0;
    b = 1e300;
    if (!box.on) return true;
    for (int i = 0; i < 3; ++i) {
        if (ray.d[i] == 0) {
            if (ray.o[i] < box.lo[i] || ray.o[i] > box.hi[i]) return false;
            continue;
        }
        double t1 = (box.lo[i] - ray.o[i]) / ray.d[i], t2 = (box.hi[i] - ray.o[i]) / ray.d[i];
        a = std::max(a, std::min(t1, t2));
        b = std::min(b, std::max(t1, t2));
    }
    return b > a;
}

// f c ∫ N(o + t d) T(t) dt over the ray's interval [t_in, t_out] inside the medium, by
// composite Simpson over that interval clipped to ±8 standard deviations of the Gaussian's
// largest axis around the ray's closest approach (the integrand is smooth there), through a
// heterogeneous medium of extinction sigma · density: T(t) = exp(-sigma (depth(t_in, t0) +
// the trapezoid rule of density on the quadrature's own nodes from t0)), depth the density's
// exact integral along the ray.
template <class Density, class Depth>
glm::dvec3 quadrature_radiance_grid(const Gaussian &g, const Ray &ray, const glm::dvec3 &sigma,
                                    const TestBox &box, const Density &density, const Depth &depth) {
    dmat3 cov = g.cov.mat();
    dmat3 inv = glm::inverse(cov);
    double norm = 1.0 / std::sqrt(std::pow(2 * M_PI, 3) * glm::determinant(cov));
    double reach = 8 * std::sqrt(cov[0][0] + cov[1][1] + cov[2][2]);
    double tc = glm::dot(g.mean - ray.o, ray.d);
    {  // the ray's least Mahalanobis distance from the mean: beyond 8, below e^-32 of the peak
        const glm::dvec3 delta = g.mean - ray.o, pd = inv * ray.d;
        const double b = glm::dot(pd, delta);
        if (glm::dot(delta, inv * delta) - b * b / glm::dot(pd, ray.d) > 64) return glm::dvec3(0.0);
    }
    double t_in, t_out;
    if (!inside_interval(ray, box, t_in, t_out)) return glm::dvec3(0.0);
    double t0 = std::max(t_in, tc - reach), t1 = std::min(t_out, tc + reach);
    if (t1 <= t0) return glm::dvec3(0.0);
    const int n = 4000;
    double h = (t1 - t0) / n;
    double tau = depth(t_in, t0), prev = density(ray.o + t0 * ray.d);
    glm::dvec3 sum(0.0);
    for (int i = 0; i <= n; ++i) {
        double t = t0 + i * h;
        glm::dvec3 p = ray.o + t * ray.d, r = p - g.mean;
        double rho = density(p);
        if (i > 0) tau += 0.5 * h * (prev + rho);
        prev = rho;
        double dens = norm * std::exp(-0.5 * glm::dot(r, inv * r));
        double w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
        sum += w * dens * glm::exp(-sigma * tau);
    }
    return sum * (h / 3) * g.power / (4 * M_PI);
}

// The same in a homogeneous medium: T(t) = exp(-sigma (t - t_in)).
inline glm::dvec3 quadrature_radiance(const Gaussian &g, const Ray &ray, const glm::dvec3 &sigma,
                                      const TestBox &box = {}) {
    return quadrature_radiance_grid(
        g, ray, sigma, box, [](const glm::dvec3 &) { return 1.0; }, [](double a, double b) { return b - a; });
}

inline Image quadrature_image(const Camera &cam, const std::vector<Gaussian> &gs, const glm::dvec3 &sigma,
                              const TestBox &box = {}) {
    Image img(cam.width, cam.height);
    for (int y = 0; y < cam.height; ++y)
        for (int x = 0; x < cam.width; ++x) {
            Ray r = cam.ray(x + 0.5, y + 0.5);
            glm::dvec3 v(0.0);
            for (const Gaussian &g : gs) v += quadrature_radiance(g, r, sigma, box);
            for (int c = 0; c < 3; ++c) img.at(x, y)[c] = float(v[c]);
        }
    return img;
}

struct ImageError {
    double max_abs = 0;       // largest |got - want| over pixels and channels
    double max_rel_peak = 0;  // max_abs / the reference's largest value
    double rel_l1 = 0;        // sum |got - want| / sum |want|
    double sum_ratio = 0;     // sum got / sum want
};

inline ImageError image_error(const Image &got, const Image &want) {
    ImageError e;
    double peak = 0, diff = 0, ref = 0, sg = 0;
    for (size_t i = 0; i < want.rgb.size(); ++i) {
        double d = std::fabs(double(got.rgb[i]) - double(want.rgb[i]));
        e.max_abs = std::max(e.max_abs, d);
        peak = std::max(peak, std::fabs(double(want.rgb[i])));
        diff += d;
        ref += std::fabs(double(want.rgb[i]));
        sg += double(got.rgb[i]);
    }
    e.max_rel_peak = peak > 0 ? e.max_abs / peak : e.max_abs;
    e.rel_l1 = ref > 0 ? diff / ref : diff;
    e.sum_ratio = ref > 0 ? sg / ref : 0;
    return e;
}

}  // namespace vp::test
