#include "splat/math.h"

#include <algorithm>
#include <cmath>

#include <cerf.h>
#include <tbb/parallel_for.h>

#include "render/phase_lobe.h"
#include "tree/integrals.h"
#include "util/error.h"
#include "util/sampling.h"

namespace vp {

namespace {

constexpr double kTwoPi = 6.283185307179586;

Sym3 sym_of(const float *v) { return {v[0], v[1], v[2], v[3], v[4], v[5]}; }

// log Q(x), Q = 1 - Phi the standard normal upper tail, without underflow.
double log_upper_tail(double x) {
    if (x == INFINITY) return -INFINITY;
    if (x < 0) return std::log(1 - 0.5 * std::erfc(-x / std::sqrt(2.0)));
    double z = x / std::sqrt(2.0);
    return std::log(0.5 * erfcx(z)) - z * z;
}

// log(Phi(b) - Phi(a)) for a < b (b may be +infinity), stable in both tails.
double log_normal_mass(double a, double b) {
    if (a < -8 && b > 8) return 0;  // the usual case, a segment around the whole Gaussian: 1 - 1e-15
    if (a >= 0) {                   // both in the upper tail: Q(a) - Q(b)
        double la = log_upper_tail(a), lb = log_upper_tail(b);
        return la + std::log1p(-std::exp(lb - la));
    }
    if (b <= 0) {  // both in the lower tail: Q(-b) - Q(-a)
        double lb = log_upper_tail(-b), la = log_upper_tail(-a);
        return lb + std::log1p(-std::exp(la - lb));
    }
    return std::log1p(-(std::exp(log_upper_tail(-a)) + std::exp(log_upper_tail(b))));
}

// Roots c of (x - c z)² = k² (s_xx - 2 c s_xz + c² s_zz): the tangents through the camera of
// the cutoff ellipsoid along one image axis. Requires z² > k² s_zz.
void tangent_range(double x, double z, double sxx, double sxz, double szz, double k2, double &lo,
                   double &hi) {
    double a = z * z - k2 * szz, b = x * z - k2 * sxz, c = x * x - k2 * sxx;
    double disc = std::sqrt(std::max(0.0, b * b - a * c));
    lo = (b - disc) / a;
    hi = (b + disc) / a;
}

}  // namespace

bool SplatMedium::segment(const Ray &ray, double &t_in, double &t_out) const {
    t_in = 0;
    t_out = INFINITY;
    if (!bounded) return true;
    for (int i = 0; i < 3; ++i) {  // slabs
        if (ray.d[i] == 0) {
            if (ray.o[i] < box_min[i] || ray.o[i] > box_max[i]) return false;
            continue;
        }
        double ta = (box_min[i] - ray.o[i]) / ray.d[i], tb = (box_max[i] - ray.o[i]) / ray.d[i];
        t_in = std::max(t_in, std::min(ta, tb));
        t_out = std::min(t_out, std::max(ta, tb));
    }
    return t_out > t_in;
}

SplatInstance make_instance(const Gaussian &g, const SplatMedium &medium, const glm::dvec3 &eye) {
    Cholesky ch(g.cov);
    if (!ch.ok) fail("covariance is not positive definite");
    Sym3 p = ch.inverse();
    SplatInstance s{};
    double f = kIsotropicPhase;
    if (medium.g != 0) {
        const glm::dvec3 to = g.mean - eye;
        const double len = glm::length(to);
        const glm::dvec3 out = len > 0 ? -to / len : -g.lobe.mu;  // direction of travel to the eye
        f = lobes_phase(medium.g, g.direct, prepare_hg_lobe(g.direct_lobe), prepare_hg_lobe(g.lobe), out);
    }
    double norm = f / kTwoPi * std::exp(-0.5 * ch.log_det());
    for (int i = 0; i < 3; ++i) {
        s.mean[i] = float(g.mean[i]);
        s.colour[i] = float(g.power[i] * norm);
    }
    for (int i = 0; i < 6; ++i) {
        s.cov[i] = float(g.cov.data()[i]);
        s.prec[i] = float(p.data()[i]);
    }
    return s;
}

std::vector<SplatInstance> make_instances(const std::vector<Gaussian> &gs, const SplatMedium &medium,
                                          const glm::dvec3 &eye) {
    std::vector<SplatInstance> out;
    out.reserve(gs.size());
    for (size_t i = 0; i < gs.size(); ++i) {
        try {
            out.push_back(make_instance(gs[i], medium, eye));
        } catch (const Error &e) {
            fail("Gaussian %zu: %s", i, e.what());
        }
    }
    return out;
}

SplatLocal splat_local(const glm::dvec3 &eye, const SplatMedium &medium, const SplatInstance &g) {
    SplatLocal l;
    const DensityGrid &grid = *medium.grid;
    const glm::dvec3 mu(g.mean[0], g.mean[1], g.mean[2]), delta = mu - eye;
    const double s0 = glm::length(delta);
    if (!(s0 > 0)) {  // the eye at the mean: no ray to it, nothing before it
        l.sigma = medium.sigma_t * grid.density(mu);
        return l;
    }
    const glm::dvec3 d0 = delta / s0;
    double t_in, t_out;
    if (!medium.segment({eye, d0}, t_in, t_out)) {
        // The ray to the mean misses the box; pixels that reach the Gaussian's tails in it
        // attenuate from their own entry at the density of the box's point nearest the mean.
        l.sigma = medium.sigma_t * grid.density(glm::clamp(mu, medium.box_min, medium.box_max));
        return l;
    }
    const double sd = std::sqrt(sym_of(g.cov).quad(d0));
    // The window [a, b]: 2 sd long (the segment if shorter), as near the mean as the segment
    // allows. A Gaussian before or beyond the segment thus takes the density where its tail
    // enters the medium, and a constant grid stays exactly the homogeneous medium.
    const double len = std::min(2 * sd, t_out - t_in);
    const double a = std::clamp(s0 - sd, t_in, std::max(t_in, t_out - len)), b = a + len;
    double before = 0;
    // Block by block: an empty or constant block in one step, the others by Simpson per lattice
    // cell (exact for the trilinear density; cheaper than the pieces' mean densities).
    grid.blocks(eye, d0, t_in, a, [&](const DensityGrid::Block &k) {
        before += k.lo == k.hi ? double(k.hi) * (k.t1 - k.t0) : grid.optical_depth(eye, d0, k.t0, k.t1);
        return true;
    });
    // mean_density is exact for a constant region, so a constant grid's sigma is the
    // homogeneous medium's to the bit.
    const double rho = len > 0 ? grid.mean_density(eye, d0, a, b) : 0.0;
    const double m = 0.5 * (a + b), tau_m = before + rho * (m - a);
    for (int ch = 0; ch < 3; ++ch) {
        l.sigma[ch] = medium.sigma_t[ch] * rho;
        l.log_att[ch] = l.sigma[ch] * (m - t_in) - medium.sigma_t[ch] * tau_m;
    }
    return l;
}

std::vector<SplatLocal> splat_locals(const glm::dvec3 &eye, const SplatMedium &medium,
                                     const std::vector<SplatInstance> &gs) {
    std::vector<SplatLocal> out;
    if (!medium.grid) return out;
    out.resize(gs.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, gs.size(), 256),
                      [&](const tbb::blocked_range<size_t> &r) {
                          for (size_t i = r.begin(); i != r.end(); ++i)
                              out[i] = splat_local(eye, medium, gs[i]);
                      });
    return out;
}

SplatPath choose_path(const Camera &cam, const SplatMedium &medium, const glm::dvec3 &mu, const Sym3 &cov,
                      const Sym3 &prec, const SplatSettings &s, double &t_in, double &t_out) {
    t_in = 0;
    t_out = INFINITY;
    const glm::dvec3 delta = mu - cam.position;
    const double z = glm::dot(delta, cam.forward);
    const double z_ext = s.cutoff * std::sqrt(cov.quad(cam.forward));
    if (z + z_ext <= 0) return SplatPath::Culled;  // the cutoff ellipsoid lies behind the camera
    if (prec.quad(delta) < s.exact_within * s.exact_within || z - z_ext <= 0) return SplatPath::Exact;
    if (medium.bounded) {
        glm::dvec3 r = s.cutoff * glm::sqrt(glm::dvec3(cov.xx, cov.yy, cov.zz));
        if (glm::any(glm::lessThan(mu + r, medium.box_min)) ||
            glm::any(glm::greaterThan(mu - r, medium.box_max)))
            return SplatPath::Culled;  // no part of it lies in the medium
        const double s0 = glm::length(delta);
        const glm::dvec3 d0 = delta / s0;
        if (!medium.segment({cam.position, d0}, t_in, t_out)) return SplatPath::EwaCut;
        // A box face cuts the Gaussian along the view: which part is cut varies over the
        // splat, so every fragment integrates its own segment.
        const double reach = s.cutoff * std::sqrt(cov.quad(d0));
        if (t_in > s0 - reach || t_out < s0 + reach) return SplatPath::EwaCut;
    }
    return SplatPath::Ewa;
}

double trimmed_cutoff(double peak, const SplatSettings &s) {
    const double lo = std::min(kMinTrimCutoff, s.cutoff), tau = s.tail * s.reference;
    if (!(tau > 0) || !(peak > 0)) return s.cutoff;
    const double ratio = peak / tau;
    if (ratio >= std::exp(0.5 * s.cutoff * s.cutoff)) return s.cutoff;
    if (ratio <= std::exp(0.5 * lo * lo)) return lo;
    return std::sqrt(2 * std::log(ratio));
}

// The exact path's pixel rectangle: the ellipsoid's tangent range on screen, or where it
// reaches behind the camera plane, a bound of the part in front of it. Culled if empty.
static void exact_footprint(const Camera &cam, const Sym3 &cov, double x, double y, double z,
                            const SplatSettings &s, SplatFootprint &fp) {
    const double k2 = s.cutoff * s.cutoff;
    const double s_ff = cov.quad(cam.forward);
    const double z_ext = s.cutoff * std::sqrt(s_ff);
    const double pa = 1.0 / cam.focal_pixels();
    const double W = cam.width, H = cam.height;
    if (z - z_ext <= 0) {
        // The ellipsoid reaches behind the camera plane: bound the part in front of it by
        // its camera-aligned box, each coordinate's tangent range over the box's depths.
        const double ex = s.cutoff * std::sqrt(cov.quad(cam.right));
        const double ey = s.cutoff * std::sqrt(cov.quad(cam.up));
        const double z1 = z + z_ext, z0 = std::max(z - z_ext, 1e-6 * (std::fabs(z) + z_ext));
        const double xl = std::min((x - ex) / z0, (x - ex) / z1), xh = std::max((x + ex) / z0, (x + ex) / z1);
        const double yl = std::min((y - ey) / z0, (y - ey) / z1), yh = std::max((y + ey) / z0, (y + ey) / z1);
        fp.rect_min = {std::clamp(0.5 * W + xl / pa, 0.0, W), std::clamp(0.5 * H - yh / pa, 0.0, H)};
        fp.rect_max = {std::clamp(0.5 * W + xh / pa, 0.0, W), std::clamp(0.5 * H - yl / pa, 0.0, H)};
    } else {
        double lo, hi;
        tangent_range(x, z, cov.quad(cam.right), glm::dot(cam.right, cov.mul(cam.forward)), s_ff, k2, lo, hi);
        fp.rect_min.x = std::max(0.0, 0.5 * W + lo / pa);
        fp.rect_max.x = std::min(W, 0.5 * W + hi / pa);
        tangent_range(y, z, cov.quad(cam.up), glm::dot(cam.up, cov.mul(cam.forward)), s_ff, k2, lo, hi);
        fp.rect_min.y = std::max(0.0, 0.5 * H - hi / pa);
        fp.rect_max.y = std::min(H, 0.5 * H - lo / pa);
    }
    if (fp.rect_min.x >= fp.rect_max.x || fp.rect_min.y >= fp.rect_max.y) fp.path = SplatPath::Culled;
}

SplatFootprint project_splat(const Camera &cam, const SplatMedium &medium, const SplatInstance &g,
                             const SplatSettings &s, const SplatLocal *local) {
    const glm::dvec3 &sigma = local ? local->sigma : medium.sigma_t;
    SplatFootprint fp;
    fp.cutoff = s.cutoff;
    const glm::dvec3 mu(g.mean[0], g.mean[1], g.mean[2]);
    const Sym3 cov = sym_of(g.cov), prec = sym_of(g.prec);
    double t_in, t_out;
    fp.path = choose_path(cam, medium, mu, cov, prec, s, t_in, t_out);
    if (fp.path == SplatPath::Culled) return fp;
    const glm::dvec3 delta = mu - cam.position;
    const double x = glm::dot(delta, cam.right), y = glm::dot(delta, cam.up);
    const double z = glm::dot(delta, cam.forward);
    const double s0 = glm::length(delta);
    const glm::dvec3 d0 = delta / s0;
    const double pa = 1.0 / cam.focal_pixels();
    const double W = cam.width, H = cam.height;

    if (fp.path == SplatPath::Exact) {
        exact_footprint(cam, cov, x, y, z, s, fp);
        return fp;
    }

    // Rows of the projection Jacobian (pixels per metre; v grows downwards).
    const glm::dvec3 j1 = (cam.right - (x / z) * cam.forward) / (z * pa);
    const glm::dvec3 j2 = -(cam.up - (y / z) * cam.forward) / (z * pa);
    const glm::dvec3 sj1 = cov.mul(j1), sj2 = cov.mul(j2), sd0 = cov.mul(d0);
    double a = glm::dot(j1, sj1), b = glm::dot(j1, sj2), c = glm::dot(j2, sj2);
    const glm::dvec2 k(glm::dot(j1, sd0), glm::dot(j2, sd0));  // cov(pixel offset, s)
    const double v3 = 1.0 / prec.quad(d0);                     // var(s | pixel offset)
    const double s_rr = glm::dot(d0, sd0);                     // var(s)
    fp.centre = {0.5 * W + x / (z * pa), 0.5 * H - y / (z * pa)};

    const bool cut = fp.path == SplatPath::EwaCut;
    glm::dvec3 log_amp;
    for (int ch = 0; ch < 3; ++ch) {
        double sg = sigma[ch], m = s0 - sg * v3, sd = std::sqrt(v3);
        log_amp[ch] = 0.5 * sg * sg * s_rr;  // EwaCut: the fragments do the segment's part
        if (!cut) log_amp[ch] += -sg * (s0 - t_in) + log_normal_mass((t_in - m) / sd, (t_out - m) / sd);
        if (local) log_amp[ch] += local->log_att[ch];
    }
    const double det = a * c - b * b;
    a += s.blur;
    c += s.blur;
    // Eigen-axes of [[a, b], [b, c]]: e1 along the larger eigenvalue, e2 = e1 turned by +90°.
    const double half_diff = 0.5 * (a - c), r = std::hypot(half_diff, b);
    glm::dvec2 e1 = half_diff >= 0 ? glm::dvec2(half_diff + r, b) : glm::dvec2(b, r - half_diff);
    e1 = r > 0 ? e1 / glm::length(e1) : glm::dvec2(1, 0);
    const glm::dvec2 e2(-e1.y, e1.x);
    double l1 = 0.5 * (a + c) + r, l2 = std::max(0.5 * (a + c) - r, 0.5 * (a + c) * 1e-12);
    // A coarse level's B-spline upsampling cascade blurs: take its variance out
    // of the splat it draws (the same eigen-axes), so that the upsampled splat is the sharp one.
    fp.level = multires_level(l2, s.multires);
    l1 -= upsampling_variance(fp.level);
    l2 -= upsampling_variance(fp.level);
    const double det_b = l1 * l2;
    fp.axis_x = e1 * std::sqrt(l1);
    fp.axis_y = e2 * std::sqrt(l2);
    const double scale = std::sqrt(v3 * det / det_b);
    for (int ch = 0; ch < 3; ++ch) {
        glm::dvec2 shift = -sigma[ch] * k;  // the peak moves towards the camera
        fp.gx[ch] = glm::dot(e1, shift) / std::sqrt(l1);
        fp.gy[ch] = glm::dot(e2, shift) / std::sqrt(l2);
        fp.amp[ch] = g.colour[ch] * scale * std::exp(log_amp[ch]);
    }
    // The quad keeps erf(cutoff / sqrt 2)² of the splat: scale it back to its whole integral.
    fp.cutoff = trimmed_cutoff(std::max({fp.amp.x, fp.amp.y, fp.amp.z}), s);
    const double kept = std::erf(fp.cutoff / std::sqrt(2.0));
    fp.amp /= kept * kept;
    fp.quad_centre = {(fp.gx.x + fp.gx.y + fp.gx.z) / 3, (fp.gy.x + fp.gy.y + fp.gy.z) / 3};
    if (cut) {
        fp.s0 = s0;
        fp.sd = std::sqrt(v3);
    }
    return fp;
}

glm::dvec3 exact_ray_radiance(const SplatInstance &g, const Ray &ray, const SplatMedium &medium,
                              const SplatLocal *local) {
    double t0, t1;
    if (!medium.segment(ray, t0, t1)) return glm::dvec3(0.0);
    // The segment integral of tree/integrals, from where the medium starts (attenuation is
    // measured from there). colour already holds f c (2 pi)^-1 |Sigma|^-1/2, so the Gaussian's
    // own normalisation is the remaining (2 pi)^-1/2.
    RayGaussian rg;
    rg.mean = glm::dvec3(g.mean[0], g.mean[1], g.mean[2]);
    rg.precision = sym_of(g.prec);
    rg.norm = 1.0 / std::sqrt(2 * kPi);
    const RayQuadratic q = ray_quadratic(rg, ray.o + t0 * ray.d, ray.d);
    const glm::dvec3 v = segment_integral_rgb(rg, q, local ? local->sigma : medium.sigma_t, 0.0, t1 - t0);
    if (local) return glm::dvec3(g.colour[0], g.colour[1], g.colour[2]) * glm::exp(local->log_att) * v;
    return glm::dvec3(g.colour[0], g.colour[1], g.colour[2]) * v;
}

int multires_level(double minor_variance, double multires) {
    int level = 0;
    if (multires > 0)
        while (level < kMaxSplatLevel && minor_variance >= upsampling_variance(level + 1) +
                                                               double(4 << 2 * level) * multires * multires)
            ++level;
    return level;
}

int splat_level(const SplatFootprint &fp) {
    return fp.path == SplatPath::Ewa || fp.path == SplatPath::EwaCut ? fp.level : 0;
}

glm::dvec3 eval_footprint(const Camera &cam, const SplatMedium &medium, const SplatInstance &g,
                          const SplatFootprint &fp, const SplatSettings &, double x, double y,
                          const SplatLocal *local) {
    if (fp.path == SplatPath::Exact) {
        if (x < fp.rect_min.x || x > fp.rect_max.x || y < fp.rect_min.y || y > fp.rect_max.y)
            return glm::dvec3(0.0);
        return exact_ray_radiance(g, cam.ray(x, y), medium, local);
    }
    if (fp.path != SplatPath::Ewa && fp.path != SplatPath::EwaCut) return glm::dvec3(0.0);
    glm::dvec2 w = glm::dvec2(x, y) - fp.centre;
    glm::dvec2 p(glm::dot(w, fp.axis_x) / glm::dot(fp.axis_x, fp.axis_x),
                 glm::dot(w, fp.axis_y) / glm::dot(fp.axis_y, fp.axis_y));
    glm::dvec2 q = p - fp.quad_centre;
    if (std::fabs(q.x) > fp.cutoff || std::fabs(q.y) > fp.cutoff) return glm::dvec3(0.0);
    glm::dvec3 out;
    for (int ch = 0; ch < 3; ++ch) {
        double dx = p.x - fp.gx[ch], dy = p.y - fp.gy[ch];
        out[ch] = fp.amp[ch] * std::exp(-0.5 * (dx * dx + dy * dy));
    }
    if (fp.path == SplatPath::EwaCut) {
        // This pixel's ray: its medium segment, measured from its point nearest mu (in
        // Mahalanobis distance) in units of sd. Segment and Gaussian fan out with the rays
        // alike, so these differences are what the affine model gets right.
        Ray ray = cam.ray(x, y);
        double t0, t1;
        if (!medium.segment(ray, t0, t1)) return glm::dvec3(0.0);
        const Sym3 prec = sym_of(g.prec);
        const glm::dvec3 pd = prec.mul(ray.d), delta = glm::dvec3(g.mean[0], g.mean[1], g.mean[2]) - ray.o;
        const double tc = glm::dot(pd, delta) / glm::dot(pd, ray.d);
        const double z_in = (t0 - tc) / fp.sd, z_out = (t1 - tc) / fp.sd;
        auto cdf = [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); };
        for (int ch = 0; ch < 3; ++ch) {
            double sg = local ? local->sigma[ch] : medium.sigma_t[ch], shift = sg * fp.sd;
            out[ch] *= std::exp(-sg * (fp.s0 - t0)) * (cdf(z_out + shift) - cdf(z_in + shift));
        }
    }
    return out;
}

Image render_splats_cpu(const Camera &cam, const SplatMedium &medium, const std::vector<SplatInstance> &gs,
                        const SplatSettings &settings) {
    SplatSettings s = settings;
    s.multires = 0;  // every splat at full resolution: no upsampling blur to take out
    Image img(cam.width, cam.height);
    const std::vector<SplatLocal> locals = splat_locals(cam.position, medium, gs);
    for (size_t i = 0; i < gs.size(); ++i) {
        const SplatInstance &g = gs[i];
        const SplatLocal *local = locals.empty() ? nullptr : &locals[i];
        SplatFootprint fp = project_splat(cam, medium, g, s, local);
        if (fp.path == SplatPath::Culled) continue;
        glm::dvec2 lo = fp.rect_min, hi = fp.rect_max;
        if (fp.path == SplatPath::Ewa || fp.path == SplatPath::EwaCut) {
            lo = glm::dvec2(1e300);
            hi = glm::dvec2(-1e300);
            for (int corner = 0; corner < 4; ++corner) {
                glm::dvec2 p =
                    fp.quad_centre + fp.cutoff * glm::dvec2(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1);
                glm::dvec2 q = fp.centre + p.x * fp.axis_x + p.y * fp.axis_y;
                lo = glm::min(lo, q);
                hi = glm::max(hi, q);
            }
        }
        int x0 = std::max(0, int(std::floor(lo.x))), x1 = std::min(cam.width - 1, int(std::ceil(hi.x)));
        int y0 = std::max(0, int(std::floor(lo.y))), y1 = std::min(cam.height - 1, int(std::ceil(hi.y)));
        for (int py = y0; py <= y1; ++py)
            for (int px = x0; px <= x1; ++px) {
                glm::dvec3 v = eval_footprint(cam, medium, g, fp, s, px + 0.5, py + 0.5, local);
                float *o = img.at(px, py);
                for (int ch = 0; ch < 3; ++ch) o[ch] += float(v[ch]);
            }
    }
    return img;
}

namespace {
void two_sigma_box(const std::vector<Gaussian> &gs, glm::dvec3 &lo, glm::dvec3 &hi) {
    lo = glm::dvec3(1e300);
    hi = glm::dvec3(-1e300);
    for (const Gaussian &g : gs) {
        glm::dvec3 r = 2.0 * glm::sqrt(glm::dvec3(g.cov.xx, g.cov.yy, g.cov.zz));
        lo = glm::min(lo, g.mean - r);
        hi = glm::max(hi, g.mean + r);
    }
    if (gs.empty()) lo = hi = glm::dvec3(0.0);
}
}  // namespace

glm::dvec3 gaussians_centre(const std::vector<Gaussian> &gs) {
    glm::dvec3 lo, hi;
    two_sigma_box(gs, lo, hi);
    return 0.5 * (lo + hi);
}

Camera frame_gaussians(const std::vector<Gaussian> &gs, double vfov, int width, int height) {
    glm::dvec3 lo, hi;
    two_sigma_box(gs, lo, hi);
    glm::dvec3 centre = 0.5 * (lo + hi);
    double radius = std::max(0.5 * glm::length(hi - lo), 1e-6);
    double half_v = vfov * 3.14159265358979323846 / 360.0;
    double half_h = std::atan(std::tan(half_v) * width / height);
    double dist = radius / std::sin(std::min(half_v, half_h));
    return Camera(centre + glm::dvec3(0, 0, dist), centre, glm::dvec3(0, 1, 0), vfov, width, height);
}

}  // namespace vp
