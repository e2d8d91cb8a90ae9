// The maths of gmm-splat (docs/method.md §20), in double precision on the CPU. The GLSL in
// splat_renderer.cpp mirrors project_splat() and the exact path line by line; the CPU versions
// here are the reference the GL output is tested against, and the documentation of what the
// shaders compute.
//
// What a pixel shows: the in-scattered radiance of the medium along its eye ray,
//   L = sum_s f c_s ∫_0^∞ N(o + t d; mu_s, Sigma_s) T(t) dt,   f = 1/(4 pi),
// c_s the Gaussian's RGB power, T the transmittance from the camera (docs/method.md §2.2, §13.1).
//
// The medium: a homogeneous sigma_t everywhere, or inside a box only. A ray's medium segment
// is [t_in, t_out] (t_in >= 0); light scatters only there (that is where the photons, and so
// the Gaussians' power, live), attenuated by T(t) = exp(-sigma_t (t - t_in)). This is
// gmm-render's model too, so both integrate each Gaussian over the same segment.
//
// EWA path (far Gaussians). Parametrise space near mu by (u, v, s): pixel coordinates and the
// distance along the pixel's ray, x = o + s d(u, v), and linearise about mu (Zwicker et al.
// 2002). The first two rows of the inverse Jacobian are the projection Jacobian J (2x3, pixels
// per metre), its third row is d0ᵀ (d0 = unit direction to mu, s0 = |mu - o|). Integrating
// the Gaussian over s then gives a 2D Gaussian in pixels with covariance Sigma2 = J Sigma Jᵀ:
//   I(q) = (2 pi)^-1 |Sigma|^-1/2 sqrt(v3) exp(-1/2 wᵀ Sigma2⁻¹ w),  w = q - q0,
// with v3 = 1 / (d0ᵀ Sigma⁻¹ d0) the variance along the ray given w. Integrating T against the
// conditional Gaussian of s given w (mean s0 + kᵀ Sigma2⁻¹ w, k = J Sigma d0) is exact in the
// linearised model: it attenuates by T(s0) exp(sigma² var(s) / 2), shifts the splat by
// -sigma k pixels, and the segment limits (on the ray through mu; Gaussians a limit cuts are
// EwaCut splats, below, which integrate per fragment) multiply by
// Phi((t_out - s0 + sigma v3) / sqrt v3) - Phi((t_in - s0 + sigma v3) / sqrt v3). So the splat is
// amp · exp(-1/2 |p - g|²) in local coordinates p on Sigma2's eigen-axes, on a quad of ±cutoff
// standard deviations, scaled by 1 / erf(cutoff / sqrt 2)² so that it keeps its whole
// integral (at cutoff 3 this cuts the image error against the exact integral fivefold on a
// dense mixture, and lets a smaller cutoff trade accuracy for fill). The linearisation ignores how
// pixel rays fan out over the Gaussian's depth: the error is first order in extent / distance
// (about 1% of the peak at 1/50).
//
// Exact path (near Gaussians: the camera within `exact_within` Mahalanobis units, or the
// cutoff ellipsoid reaching behind the camera, where EWA's affine map fails): each pixel
// evaluates the closed-form integral over its own medium segment (docs/method.md §10.1–§10.2, §13.4), on a
// quad bounding the cutoff ellipsoid's silhouette (the whole image if it reaches the camera).
#pragma once
#include <memory>
#include <vector>

#include "scene/camera.h"
#include "io/gmm_file.h"
#include "io/image.h"
#include "scene/grid_medium.h"
#include "scene/medium.h"

namespace vp {

// The medium the camera looks through: unbounded, or filling an axis-aligned box; homogeneous,
// or a density grid (scene/grid_medium.h), whose transmittance each Gaussian takes per frame
// from its SplatLocal (below).
struct SplatMedium {
    glm::dvec3 sigma_t{0.0};                  // RGB extinction per unit length (a grid's: per unit density)
    std::shared_ptr<const DensityGrid> grid;  // null: homogeneous
    double g = 0;  // HG asymmetry: splats are weighted by their lobes toward the eye
    bool bounded = false;
    glm::dvec3 box_min{0.0}, box_max{0.0};
    // The ray's medium segment [t_in, t_out], t_in >= 0 (t_out = infinity when unbounded);
    // false if the ray misses the medium.
    bool segment(const Ray &ray, double &t_in, double &t_out) const;
};

struct SplatSettings {
    double cutoff = 3;        // quad half-width in standard deviations (EWA; the splat is rescaled
                              // to keep its integral), ellipsoid bound (exact)
    double blur = 0;          // px² added to the screen covariance (1/12: a pixel box's variance)
    double exact_within = 3;  // camera Mahalanobis distance below which the exact path draws
    // Multi-resolution splatting: an EWA splat is drawn into a target 2^L times coarser
    // (L <= kMaxSplatLevel) and added back by a cascade of cubic B-spline upsamplings when
    // its minor standard deviation, less the cascade's blur, still spans `multires` texels
    // there. The splat drawn there is the sharp one minus the cascade's variance
    // (4 (4^L - 1) / 9 px² per axis), so the upsampled splat has the right covariance; what
    // is left is the kernel's higher cumulants, a peak error of about 6 / (2 pi multires)^4:
    // 0.4% at 1 (docs/method.md §20.6), for the narrowest splats of a level only (overlapping
    // splats err far less). 4^L times fewer fragments. 0 draws everything at full size.
    double multires = 1;
    // Tail trimming (EWA splats): a splat's quad shrinks to where its peak amp has fallen to
    // tail · reference, renormalised like the full quad, but never below kMinTrimCutoff nor
    // beyond cutoff. `reference` is the radiance shown as white (0: none, no trimming); gmm-splat
    // sets it from the first frame's exposure for the window, later PNG frames and --bench,
    // never for EXR. Each splat's dropped tail stays below tail of white; where splats overlap
    // the errors add up to a few tails (0.26% of white at most at 1e-4 on the 64K benchmark
    // mixture, which it halves the fragments of).
    double tail = 1e-4;
    double reference = 0;
};
constexpr double kMinTrimCutoff = 1;
// The quad half-width, in standard deviations, of an EWA splat whose untrimmed peak is `peak`
// (its largest channel): the solution of peak exp(-r²/2) = tail · reference, clamped to
// [min(kMinTrimCutoff, cutoff), cutoff].
double trimmed_cutoff(double peak, const SplatSettings &s);
constexpr int kMaxSplatLevel = 3;
// The coarsest level L whose splat keeps a minor variance (px²) of at least (multires 2^L)²
// after upsampling_variance(L) is taken out (0: multires off).
int multires_level(double minor_variance, double multires);
// The variance (px², per image axis) that the upsampling cascade from level L to the image
// adds: cubic B-splines of (2^l)² / 3 for l = L..1.
inline double upsampling_variance(int level) { return 4.0 * double((1 << 2 * level) - 1) / 9.0; }

// One Gaussian as the GPU receives it (std430-free plain floats, 72 bytes).
struct SplatInstance {
    float mean[3];
    float cov[6];     // Sigma:  xx xy xz yy yz zz
    float prec[6];    // Sigma⁻¹ in the same order
    float colour[3];  // f c (2 pi)^-1 |Sigma|^-1/2 (RGB)
};
static_assert(sizeof(SplatInstance) == 72, "SplatInstance must be tightly packed");

// Throws Error if the covariance is not positive definite. In an HG medium (medium.g != 0)
// the colour's phase function f is the HG phase function averaged over the Gaussian's lobe
// (render/phase_lobe.h) toward an eye at `eye`, taken at the direction to the mean for the
// whole splat (what gmm-render evaluates per ray); g = 0 keeps 1/(4 pi), bit for bit.
SplatInstance make_instance(const Gaussian &g, const SplatMedium &medium = {}, const glm::dvec3 &eye = {});
std::vector<SplatInstance> make_instances(const std::vector<Gaussian> &gs, const SplatMedium &medium = {},
                                          const glm::dvec3 &eye = {});

// A grid medium as one Gaussian sees it from the eye, for one frame. Along the ray from the eye
// to the mean mu (medium segment [t_in, t_out], s0 = |mu - eye|) the grid's optical depth is
// taken as linear across the Gaussian: tau(t) ~ tau(m) + sigma (t - m) about the middle m of
// [a, b] = [s0 - sd, s0 + sd] (sd the Gaussian's standard deviation along the ray) slid into
// the segment (the segment if shorter), with tau(m) the grid's optical depth from t_in (exact for
// the trilinear density) and sigma = sigma_t times the mean density over [a, b]. The splat's
// closed forms then run unchanged with this sigma, measured from t_in as in a homogeneous
// medium, times exp(log_att), log_att = sigma (m - t_in) - tau(m), which makes their
// transmittance the grid's at m. Exact for a constant grid (log_att is round-off); what is
// left is the density's curvature within the Gaussian, and that every pixel of a splat takes
// the transmittance of the ray through its mean (docs/method.md §13.10).
struct SplatLocal {
    glm::dvec3 sigma{0.0};
    glm::dvec3 log_att{0.0};
};
SplatLocal splat_local(const glm::dvec3 &eye, const SplatMedium &medium, const SplatInstance &g);
// splat_local of every Gaussian, in parallel (TBB); empty for a homogeneous medium.
std::vector<SplatLocal> splat_locals(const glm::dvec3 &eye, const SplatMedium &medium,
                                     const std::vector<SplatInstance> &gs);

// EwaCut: an EWA splat a box medium's face cuts along the view. Which part of the Gaussian lies
// in the medium then varies over the splat, so each fragment integrates the conditional
// Gaussian of s over its own ray's segment.
enum class SplatPath { Culled, Ewa, Exact, EwaCut };

// What the vertex shader computes for one Gaussian.
struct SplatFootprint {
    SplatPath path = SplatPath::Culled;
    // EWA: pixel q = centre + p.x axis_x + p.y axis_y for local p in quad_centre ± cutoff;
    // radiance amp_c exp(-1/2 |p - (gx_c, gy_c)|²). cutoff: the settings' cutoff, or less
    // where tail trimming shrinks the quad (amp is renormalised for the quad it has).
    glm::dvec2 centre{0.0}, axis_x{0.0}, axis_y{0.0}, quad_centre{0.0};
    glm::dvec3 amp{0.0}, gx{0.0}, gy{0.0};
    double cutoff = 0;
    // The resolution level it is drawn at (multires_level); axis_x, axis_y and amp are then
    // those of the splat less upsampling_variance(level).
    int level = 0;
    // EwaCut: s0 = |mu - o| and sd = sqrt(v3). A fragment finds its ray's medium segment
    // [t_in, t_out] and the ray's point t_c nearest mu (Mahalanobis), z = (t - t_c) / sd, and
    // multiplies by exp(-sigma (s0 - t_in)) [Phi(z_out + sigma sd) - Phi(z_in + sigma sd)].
    double s0 = 0, sd = 0;
    // Exact: the pixel rectangle covered.
    glm::dvec2 rect_min{0.0}, rect_max{0.0};
};

// local: the Gaussian's SplatLocal in a grid medium (null: homogeneous, medium.sigma_t).
SplatFootprint project_splat(const Camera &cam, const SplatMedium &medium, const SplatInstance &g,
                             const SplatSettings &s, const SplatLocal *local = nullptr);
// project_splat's choice: culled (behind the camera, or wholly outside a box medium), exact
// (near the camera, or reaching behind it), EWA cut (a box face cuts it along the view), else
// EWA. Sets the medium segment of the ray through mu for EWA.
SplatPath choose_path(const Camera &cam, const SplatMedium &medium, const glm::dvec3 &mu, const Sym3 &cov,
                      const Sym3 &prec, const SplatSettings &s, double &t_in, double &t_out);

// The resolution level an EWA footprint is drawn at (0: full resolution).
int splat_level(const SplatFootprint &fp);

// Radiance of one footprint at image point (x, y) (pixel units, centres at +0.5); 0 outside
// its quad or rectangle. Exact footprints evaluate the closed form along the pixel's ray.
glm::dvec3 eval_footprint(const Camera &cam, const SplatMedium &medium, const SplatInstance &g,
                          const SplatFootprint &fp, const SplatSettings &s, double x, double y,
                          const SplatLocal *local = nullptr);

// The exact-path integral f c ∫ N(o + t d) exp(-sigma (t - t_in)) dt over the ray's medium
// segment, in its stable erfcx form.
glm::dvec3 exact_ray_radiance(const SplatInstance &g, const Ray &ray, const SplatMedium &medium,
                              const SplatLocal *local = nullptr);

// The CPU reference of the whole image at full resolution (multires is ignored; the GL
// renderer must match it with multires = 0). A grid medium's SplatLocals are computed here.
Image render_splats_cpu(const Camera &cam, const SplatMedium &medium, const std::vector<SplatInstance> &gs,
                        const SplatSettings &s);

// The centre of the Gaussians' 2-sigma bounding box.
glm::dvec3 gaussians_centre(const std::vector<Gaussian> &gs);
// A camera that frames the Gaussians' 2-sigma boxes, looking along -z from +z, y up.
Camera frame_gaussians(const std::vector<Gaussian> &gs, double vfov_degrees, int width, int height);

}  // namespace vp
