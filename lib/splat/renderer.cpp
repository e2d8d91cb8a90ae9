#include <epoxy/gl.h>

#include "splat/renderer.h"

#include <cmath>
#include <cstddef>
#include <malloc.h>
#include <string>

#include <tbb/parallel_for.h>

#include "util/error.h"

namespace vp {

namespace {

// Texels around a coarse level's image: the upsampling cascade's B-spline taps reach two texels
// beyond a finer level's own margin.
constexpr int kLevelMargin = 3;

// Uniforms and helpers shared by both splat programs. Every formula here is the float mirror
// of splat_math.cpp; keep them in step.
const char *kPrelude = R"(#version 330 core
uniform vec3 u_pos, u_right, u_up, u_fwd;  // camera frame (camera.h)
uniform float u_pa;                        // pixel angle: 1 / focal length in pixels
uniform vec2 u_size;                       // image width, height in pixels
uniform vec3 u_sigma_t;
uniform int u_bounded;
uniform vec3 u_box_min, u_box_max;
uniform float u_cutoff, u_blur, u_exact_within;
uniform float u_tau;        // tail trimming: tail · reference (0: off)
uniform float u_min_cutoff; // min(kMinTrimCutoff, cutoff)
uniform float u_multires;   // SplatSettings::multires
// The target drawn into: level u_level, whose texel c = q * u_level_scale + u_level_offset
// for image point q (a one-texel margin around coarse levels), u_target texels in size.
uniform int u_level;
uniform float u_level_scale, u_level_offset;
uniform vec2 u_target;

mat3 sym(vec3 a, vec3 b) { return mat3(a.x, a.y, a.z, a.y, b.x, b.y, a.z, b.y, b.z); }

const float kInf = 1e30;  // "infinity" that survives float arithmetic

// The ray's medium segment [t0, t1] (SplatMedium::segment); t1 = kInf when unbounded.
bool medium_segment(vec3 o, vec3 d, out float t0, out float t1) {
    t0 = 0.0;
    t1 = kInf;
    if (u_bounded == 0) return true;
    for (int i = 0; i < 3; ++i) {
        if (d[i] == 0.0) {
            if (o[i] < u_box_min[i] || o[i] > u_box_max[i]) return false;
            continue;
        }
        float ta = (u_box_min[i] - o[i]) / d[i], tb = (u_box_max[i] - o[i]) / d[i];
        t0 = max(t0, min(ta, tb));
        t1 = min(t1, max(ta, tb));
    }
    return t1 > t0;
}

// erfcx(z) = exp(z²) erfc(z) for z >= 0: Numerical Recipes' erfcc without its exp(-z²)
// factor; fractional error below 1.2e-7.
float erfcx_pos(float z) {
    float t = 1.0 / (1.0 + 0.5 * z);
    return t * exp(-1.26551223 + t * (1.00002368 + t * (0.37409196 + t * (0.09678418 +
           t * (-0.18628806 + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 +
           t * (-0.82215223 + t * 0.17087277)))))))));
}

float log_upper_tail(float x) {  // log Q(x), Q = 1 - Phi
    if (x >= 1e29) return -kInf;
    if (x < 0.0) return log(1.0 - 0.5 * erfcx_pos(-0.70710678 * x) * exp(-0.5 * x * x));
    float z = 0.70710678 * x;
    return log(0.5 * erfcx_pos(z)) - z * z;
}

float log_normal_mass(float a, float b) {  // log(Phi(b) - Phi(a)), a < b
    if (a >= 0.0) {
        float la = log_upper_tail(a), lb = log_upper_tail(b);
        return la + log(1.0 - exp(lb - la));
    }
    if (b <= 0.0) {
        float lb = log_upper_tail(-b), la = log_upper_tail(-a);
        return lb + log(1.0 - exp(la - lb));
    }
    return log(1.0 - exp(log_upper_tail(-a)) - exp(log_upper_tail(b)));
}

float normal_cdf(float x) {  // Phi(x)
    float z = 0.70710678 * abs(x);
    float tail = 0.5 * erfcx_pos(z) * exp(-z * z);
    return x >= 0.0 ? 1.0 - tail : tail;
}

// The image point q's ray direction, unnormalised (affine in q, so it interpolates exactly).
vec3 ray_direction(vec2 q) {
    vec2 s = vec2(q.x - 0.5 * u_size.x, 0.5 * u_size.y - q.y) * u_pa;
    return u_fwd + s.x * u_right + s.y * u_up;
}

// Which pass draws this Gaussian: 0 none, 1 EWA, 2 exact, 3 EWA cut by a box face
// (choose_path's decision); the medium segment of the ray through mu for EWA.
int splat_path(vec3 mu, vec3 delta, mat3 S, mat3 P, out float t_in, out float t_out) {
    t_in = 0.0;
    t_out = kInf;
    float z = dot(delta, u_fwd);
    float z_ext = u_cutoff * sqrt(dot(u_fwd, S * u_fwd));
    if (z + z_ext <= 0.0) return 0;
    if (dot(delta, P * delta) < u_exact_within * u_exact_within || z - z_ext <= 0.0) return 2;
    if (u_bounded != 0) {
        vec3 r = u_cutoff * sqrt(vec3(S[0][0], S[1][1], S[2][2]));
        if (any(lessThan(mu + r, u_box_min)) || any(greaterThan(mu - r, u_box_max))) return 0;
        float s0 = length(delta);
        vec3 d0 = delta / s0;
        if (!medium_segment(u_pos, d0, t_in, t_out)) return 3;
        float reach = u_cutoff * sqrt(dot(d0, S * d0));
        if (t_in > s0 - reach || t_out < s0 + reach) return 3;
    }
    return 1;
}

vec4 to_clip(vec2 q) {
    vec2 c = q * u_level_scale + u_level_offset;
    return vec4(2.0 * c.x / u_target.x - 1.0, 1.0 - 2.0 * c.y / u_target.y, 0.0, 1.0);
}

// multires_level and upsampling_variance (splat_math.h).
float upsampling_variance(int level) { return 4.0 * float((1 << 2 * level) - 1) / 9.0; }
int multires_level(float minor_variance) {
    int level = 0;
    if (u_multires > 0.0)
        while (level < 3 && minor_variance >= upsampling_variance(level + 1) +
                                                  float(4 << 2 * level) * u_multires * u_multires)
            ++level;
    return level;
}
const vec4 kCulled = vec4(2.0, 2.0, 2.0, 1.0);  // outside the clip volume
)";

// GPU projection: the Gaussians themselves, five RGBA32F texels each (set_gaussians).
const char *kGaussianInputs = R"(
uniform samplerBuffer u_data;
vec3 a_mean, a_colour;
mat3 a_S, a_P;
void fetch_gaussian() {
    int base = (gl_VertexID >> 2) * 5;
    vec4 t0 = texelFetch(u_data, base), t1 = texelFetch(u_data, base + 1);
    vec4 t2 = texelFetch(u_data, base + 2), t3 = texelFetch(u_data, base + 3);
    vec4 t4 = texelFetch(u_data, base + 4);
    a_mean = t0.xyz;
    a_S = sym(vec3(t0.w, t1.x, t1.y), vec3(t1.z, t1.w, t2.x));
    a_P = sym(vec3(t2.y, t2.z, t2.w), vec3(t3.x, t3.y, t3.z));
    a_colour = vec3(t3.w, t4.x, t4.y);
}
)";

const char *kCorner = R"(
vec2 corner() { return vec2((gl_VertexID & 1) != 0 ? 1.0 : -1.0, (gl_VertexID & 2) != 0 ? 1.0 : -1.0); }
)";

const char *kEwaVertex = R"(
out vec2 v_p;
flat out vec3 v_amp, v_gx, v_gy;
#ifdef CUT
out vec3 v_dir;
flat out vec3 v_delta, v_prec0, v_prec1;
flat out float v_s0, v_sd;
const int kPath = 3;
#else
const int kPath = 1;
#endif
void main() {
    gl_Position = kCulled;
    v_p = vec2(0.0); v_amp = vec3(0.0); v_gx = vec3(0.0); v_gy = vec3(0.0);
    fetch_gaussian();
    mat3 S = a_S, P = a_P;
    vec3 delta = a_mean - u_pos;
    float t_in, t_out;
    if (splat_path(a_mean, delta, S, P, t_in, t_out) != kPath) return;
    float x = dot(delta, u_right), y = dot(delta, u_up), z = dot(delta, u_fwd);
    float s0 = length(delta);
    vec3 d0 = delta / s0;
    vec3 j1 = (u_right - (x / z) * u_fwd) / (z * u_pa);
    vec3 j2 = -(u_up - (y / z) * u_fwd) / (z * u_pa);
    vec3 sj1 = S * j1, sj2 = S * j2, sd0 = S * d0;
    float a = dot(j1, sj1), b = dot(j1, sj2), c = dot(j2, sj2);
    vec2 k = vec2(dot(j1, sd0), dot(j2, sd0));
    float v3 = 1.0 / dot(d0, P * d0);
    float s_rr = dot(d0, sd0);
    vec2 centre = vec2(0.5 * u_size.x + x / (z * u_pa), 0.5 * u_size.y - y / (z * u_pa));
    vec3 log_amp;
    for (int ch = 0; ch < 3; ++ch) {
        float sg = u_sigma_t[ch], m = s0 - sg * v3, sd = sqrt(v3);
        log_amp[ch] = 0.5 * sg * sg * s_rr;  // EWA cut: the fragments do the segment's part
#ifndef CUT
        log_amp[ch] += -sg * (s0 - t_in) + log_normal_mass((t_in - m) / sd, (t_out - m) / sd);
#endif
    }
    float det = a * c - b * b;
    a += u_blur;
    c += u_blur;
    // Eigen-axes of [[a, b], [b, c]] (project_splat): e1 along the larger eigenvalue.
    float half_diff = 0.5 * (a - c), rr = length(vec2(half_diff, b));
    vec2 e1 = half_diff >= 0.0 ? vec2(half_diff + rr, b) : vec2(b, rr - half_diff);
    e1 = rr > 0.0 ? normalize(e1) : vec2(1.0, 0.0);
    vec2 e2 = vec2(-e1.y, e1.x);
    float l1 = 0.5 * (a + c) + rr, l2 = max(0.5 * (a + c) - rr, 0.5 * (a + c) * 1e-6);
    int level = multires_level(l2);
    if (level != u_level) return;
    l1 -= upsampling_variance(level);
    l2 -= upsampling_variance(level);
    float det_b = l1 * l2;
    float r1 = sqrt(l1), r2 = sqrt(l2);
    for (int ch = 0; ch < 3; ++ch) {
        vec2 shift = -u_sigma_t[ch] * k;
        v_gx[ch] = dot(e1, shift) / r1;
        v_gy[ch] = dot(e2, shift) / r2;
    }
    v_amp = a_colour * sqrt(v3 * det / det_b) * exp(log_amp);
    // trimmed_cutoff, and the renormalisation to the quad's erf(cutoff / sqrt 2)²
    float cutoff = u_cutoff, peak = max(v_amp.x, max(v_amp.y, v_amp.z));
    if (u_tau > 0.0 && peak > 0.0 && peak < u_tau * exp(0.5 * u_cutoff * u_cutoff))
        cutoff = peak <= u_tau * exp(0.5 * u_min_cutoff * u_min_cutoff) ? u_min_cutoff
                                                                          : sqrt(2.0 * log(peak / u_tau));
    float kept = 2.0 * normal_cdf(cutoff) - 1.0;
    v_amp /= kept * kept;
    vec2 qc = vec2(v_gx.x + v_gx.y + v_gx.z, v_gy.x + v_gy.y + v_gy.z) / 3.0;
    v_p = qc + cutoff * corner();
    vec2 q = centre + v_p.x * r1 * e1 + v_p.y * r2 * e2;
    gl_Position = to_clip(q);
#ifdef CUT
    v_dir = ray_direction(q);
    v_delta = delta;
    v_prec0 = vec3(P[0][0], P[0][1], P[0][2]);
    v_prec1 = vec3(P[1][1], P[1][2], P[2][2]);
    v_s0 = s0;
    v_sd = sqrt(v3);
#endif
}
)";

const char *kEwaFragment = R"(
in vec2 v_p;
flat in vec3 v_amp, v_gx, v_gy;
#ifdef CUT
in vec3 v_dir;
flat in vec3 v_delta, v_prec0, v_prec1;
flat in float v_s0, v_sd;
#endif
out vec4 o_colour;
void main() {
#ifdef GREY  // equal extinction in every channel: one shift, one exp
    vec2 dp = v_p - vec2(v_gx.x, v_gy.x);
    vec3 value = v_amp * exp(-0.5 * dot(dp, dp));
#else
    vec3 dx = v_p.x - v_gx, dy = v_p.y - v_gy;
    vec3 value = v_amp * exp(-0.5 * (dx * dx + dy * dy));
#endif
#ifdef CUT
    // This pixel's medium segment, from its ray's point nearest mu, in units of sd
    // (eval_footprint): the part of the Gaussian inside the medium, attenuated from t_in.
    vec3 d = normalize(v_dir);
    float t0, t1;
    if (!medium_segment(u_pos, d, t0, t1)) discard;
    vec3 pd = sym(v_prec0, v_prec1) * d;
    float tc = dot(pd, v_delta) / dot(pd, d);
    float z_in = (t0 - tc) / v_sd, z_out = (t1 - tc) / v_sd;
#ifdef GREY
    float sh = u_sigma_t.x * v_sd;
    value *= exp(-u_sigma_t.x * (v_s0 - t0)) * (normal_cdf(z_out + sh) - normal_cdf(z_in + sh));
#else
    for (int ch = 0; ch < 3; ++ch) {
        float sh = u_sigma_t[ch] * v_sd;
        value[ch] *= exp(-u_sigma_t[ch] * (v_s0 - t0)) * (normal_cdf(z_out + sh) - normal_cdf(z_in + sh));
    }
#endif
#endif
    o_colour = vec4(value, 1.0);
}
)";

// CPU projection: the records project_splat's footprints were packed into (render_cpu).
const char *kEwaRecordVertex = R"(
uniform samplerBuffer u_data;
out vec2 v_p;
flat out vec3 v_amp, v_gx, v_gy;
#ifdef CUT
out vec3 v_dir;
flat out vec3 v_delta, v_prec0, v_prec1;
flat out float v_s0, v_sd;
const int kTexels = 8;
#else
const int kTexels = 5;
#endif
void main() {
    int base = (gl_VertexID >> 2) * kTexels;
    vec4 t0 = texelFetch(u_data, base), t1 = texelFetch(u_data, base + 1);
    vec4 t2 = texelFetch(u_data, base + 2), t3 = texelFetch(u_data, base + 3);
    vec4 t4 = texelFetch(u_data, base + 4);
    v_amp = t2.xyz;
    v_gx = vec3(t2.w, t3.xy);
    v_gy = vec3(t3.zw, t4.x);
    v_p = t1.zw + t4.y * corner();  // the splat's own (trimmed) cutoff
    vec2 q = t0.xy + v_p.x * t0.zw + v_p.y * t1.xy;
    gl_Position = to_clip(q);
#ifdef CUT
    vec4 t5 = texelFetch(u_data, base + 5), t6 = texelFetch(u_data, base + 6);
    vec4 t7 = texelFetch(u_data, base + 7);
    v_dir = ray_direction(q);
    v_delta = t5.xyz;
    v_s0 = t5.w;
    v_prec0 = t6.xyz;
    v_prec1 = vec3(t6.w, t7.xy);
    v_sd = t7.z;
#endif
}
)";

const char *kExactRecordVertex = R"(
uniform samplerBuffer u_data;
flat out vec3 v_delta, v_prec0, v_prec1, v_colour;
void main() {
    int base = (gl_VertexID >> 2) * 4;
    vec4 t0 = texelFetch(u_data, base), t1 = texelFetch(u_data, base + 1);
    vec4 t2 = texelFetch(u_data, base + 2), t3 = texelFetch(u_data, base + 3);
    v_delta = t1.xyz;
    v_prec0 = vec3(t1.w, t2.xy);
    v_prec1 = vec3(t2.zw, t3.x);
    v_colour = t3.yzw;
    gl_Position = to_clip(mix(t0.xy, t0.zw, corner() * 0.5 + 0.5));
}
)";

const char *kExactVertex = R"(
flat out vec3 v_delta, v_prec0, v_prec1, v_colour;
// Tangents through the camera of the cutoff ellipsoid along one image axis (tangent_range).
vec2 tangent_range(float x, float z, float sxx, float sxz, float szz, float k2) {
    float a = z * z - k2 * szz, b = x * z - k2 * sxz, c = x * x - k2 * sxx;
    float disc = sqrt(max(0.0, b * b - a * c));
    return vec2(b - disc, b + disc) / a;
}
void main() {
    gl_Position = kCulled;
    fetch_gaussian();
    mat3 S = a_S, P = a_P;
    v_delta = vec3(0.0); v_prec0 = vec3(P[0][0], P[0][1], P[0][2]);
    v_prec1 = vec3(P[1][1], P[1][2], P[2][2]); v_colour = a_colour;
    vec3 delta = a_mean - u_pos;
    float t_in, t_out;
    if (u_level != 0 || splat_path(a_mean, delta, S, P, t_in, t_out) != 2) return;
    float x = dot(delta, u_right), y = dot(delta, u_up), z = dot(delta, u_fwd);
    float s_ff = dot(u_fwd, S * u_fwd);
    float k2 = u_cutoff * u_cutoff;
    vec2 lo, hi;
    float z_ext = u_cutoff * sqrt(s_ff);
    if (z - z_ext <= 0.0) {  // reaches behind the camera plane: its camera-aligned box
        float ex = u_cutoff * sqrt(dot(u_right, S * u_right)), ey = u_cutoff * sqrt(dot(u_up, S * u_up));
        float z1 = z + z_ext, z0 = max(z - z_ext, 1e-6 * (abs(z) + z_ext));
        vec2 l = min((vec2(x, y) - vec2(ex, ey)) / z0, (vec2(x, y) - vec2(ex, ey)) / z1);
        vec2 h = max((vec2(x, y) + vec2(ex, ey)) / z0, (vec2(x, y) + vec2(ex, ey)) / z1);
        lo = clamp(vec2(0.5 * u_size.x + l.x / u_pa, 0.5 * u_size.y - h.y / u_pa), vec2(0.0), u_size);
        hi = clamp(vec2(0.5 * u_size.x + h.x / u_pa, 0.5 * u_size.y - l.y / u_pa), vec2(0.0), u_size);
    } else {
        vec2 rx = tangent_range(x, z, dot(u_right, S * u_right), dot(u_right, S * u_fwd), s_ff, k2);
        vec2 ry = tangent_range(y, z, dot(u_up, S * u_up), dot(u_up, S * u_fwd), s_ff, k2);
        lo = max(vec2(0.0), vec2(0.5 * u_size.x + rx.x / u_pa, 0.5 * u_size.y - ry.y / u_pa));
        hi = min(u_size, vec2(0.5 * u_size.x + rx.y / u_pa, 0.5 * u_size.y - ry.x / u_pa));
    }
    if (lo.x >= hi.x || lo.y >= hi.y) return;
    v_delta = delta;
    vec2 t = corner() * 0.5 + 0.5;
    gl_Position = to_clip(mix(lo, hi, t));
}
)";

const char *kExactFragment = R"(
flat in vec3 v_delta, v_prec0, v_prec1, v_colour;
out vec4 o_colour;
void main() {
    // gl_FragCoord counts rows from the bottom; camera.h's image y grows downwards.
    vec2 s = (gl_FragCoord.xy - 0.5 * u_size) * u_pa;
    vec3 d = normalize(u_fwd + s.x * u_right + s.y * u_up);
    float t0, t1;
    if (!medium_segment(u_pos, d, t0, t1)) discard;
    bool open = t1 >= 1e29;
    mat3 P = sym(v_prec0, v_prec1);
    vec3 pd = P * d;
    float a = dot(d, pd), tb = dot(pd, v_delta) / a;
    // Mahalanobis distances from points near the Gaussian (exact_ray_radiance).
    vec3 r = v_delta - tb * d, r0 = v_delta - t0 * d, r1 = v_delta - (open ? t0 : t1) * d;
    float m2 = dot(r, P * r), q0 = dot(r0, P * r0), q1 = dot(r1, P * r1);
    float root = sqrt(0.5 * a);
    vec3 v;
    for (int ch = 0; ch < 3; ++ch) {
        float sg = u_sigma_t[ch], ts = tb - sg / a;
        float u0 = root * (t0 - ts), u1 = open ? kInf : root * (t1 - ts);
        float g0 = -0.5 * q0, g1 = -0.5 * q1 - sg * (t1 - t0);
        float gp = -0.5 * m2 - sg * (tb - t0) + sg * sg / (2.0 * a);
        if (u0 >= 0.0)
            v[ch] = exp(g0) * erfcx_pos(u0) - (open ? 0.0 : exp(g1) * erfcx_pos(u1));
        else if (u1 <= 0.0)
            v[ch] = exp(g1) * erfcx_pos(-u1) - exp(g0) * erfcx_pos(-u0);
        else
            v[ch] = exp(gp) * (2.0 - erfcx_pos(-u0) * exp(-u0 * u0) -
                               (open ? 0.0 : erfcx_pos(u1) * exp(-u1 * u1)));
    }
    o_colour = vec4(v_colour * v * (0.5 * inversesqrt(a)), 1.0);
}
)";

const char *kShowVertex = R"(#version 330 core
void main() {  // one triangle covering the viewport
    vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
    gl_Position = vec4(p, 0.0, 1.0);
}
)";

// Adds level L into level L - 1 (the next finer one): cubic B-spline upsampling, four
// bilinear taps (Sigg & Hadwiger, GPU Gems 2, ch. 20). Its kernel blurs by (2^L)² / 3 px² per
// axis, which the splats drawn there had taken out (upsampling_variance); unlike bilinear
// upsampling's tent, its spectrum falls as sinc⁴, so how a splat sits on the coarse grid
// changes the result by (h / 2 pi sd)⁴ rather than (h / 2 pi sd)².
const char *kUpsampleFragment = R"(#version 330 core
uniform sampler2D u_image;
uniform float u_src_scale, u_src_offset, u_dst_scale, u_dst_offset;
uniform vec2 u_src_size, u_dst_size;  // the targets' sizes in texels
out vec4 o_colour;
void main() {
    // The destination texel's image point (y down), the source texel coordinate, and GL's (y up).
    vec2 c = vec2(gl_FragCoord.x, u_dst_size.y - gl_FragCoord.y);
    vec2 q = (c - u_dst_offset) / u_dst_scale;
    vec2 s = q * u_src_scale + u_src_offset;
    s.y = u_src_size.y - s.y;
    vec2 x = s - 0.5, i = floor(x), f = x - i;
    vec2 f2 = f * f, f3 = f2 * f;
    vec2 w0 = (1.0 - 3.0 * f + 3.0 * f2 - f3) / 6.0, w1 = (4.0 - 6.0 * f2 + 3.0 * f3) / 6.0;
    vec2 w3 = f3 / 6.0, w2 = 1.0 - w0 - w1 - w3;
    vec2 g0 = w0 + w1, g1 = w2 + w3;
    vec2 h0 = (i - 0.5 + w1 / g0) / u_src_size, h1 = (i + 1.5 + w3 / g1) / u_src_size;
    vec3 v = g0.y * (g0.x * texture(u_image, h0).rgb + g1.x * texture(u_image, vec2(h1.x, h0.y)).rgb) +
             g1.y * (g0.x * texture(u_image, vec2(h0.x, h1.y)).rgb + g1.x * texture(u_image, h1).rgb);
    o_colour = vec4(v, 0.0);
}
)";

const char *kShowFragment = R"(#version 330 core
uniform sampler2D u_image;
uniform float u_scale;
uniform vec2 u_view;  // the window's size in pixels
out vec4 o_colour;
float srgb(float v) {
    v = clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}
void main() {
    // Same size: exact texel centres. A smaller target (the window's preview while the view
    // moves) is stretched with bilinear filtering.
    vec3 c = texture(u_image, gl_FragCoord.xy / u_view).rgb * u_scale;
    o_colour = vec4(srgb(c.r), srgb(c.g), srgb(c.b), 1.0);
}
)";

GLuint compile(GLenum type, const std::string &src, const char *name) {
    GLuint sh = glCreateShader(type);
    const char *p = src.c_str();
    glShaderSource(sh, 1, &p, nullptr);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[4096];
        glGetShaderInfoLog(sh, sizeof log, nullptr, log);
        glDeleteShader(sh);
        fail("GL: %s shader does not compile: %s", name, log);
    }
    return sh;
}

GLuint link(const std::string &vs, const std::string &fs, const char *name) {
    GLuint v = compile(GL_VERTEX_SHADER, vs, name), f = compile(GL_FRAGMENT_SHADER, fs, name);
    GLuint prog = glCreateProgram();
    glAttachShader(prog, v);
    glAttachShader(prog, f);
    glLinkProgram(prog);
    glDeleteShader(v);
    glDeleteShader(f);
    GLint ok = 0;
    glGetProgramiv(prog, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[4096];
        glGetProgramInfoLog(prog, sizeof log, nullptr, log);
        glDeleteProgram(prog);
        fail("GL: %s program does not link: %s", name, log);
    }
    return prog;
}

void set_uniforms(GLuint prog, const Camera &cam, const SplatMedium &m, const SplatSettings &s) {
    glUseProgram(prog);
    auto v3 = [&](const char *n, const dvec3 &v) {
        glUniform3f(glGetUniformLocation(prog, n), float(v.x), float(v.y), float(v.z));
    };
    auto f1 = [&](const char *n, double v) {
        glUniform1f(glGetUniformLocation(prog, n), float(v));
    };
    v3("u_pos", cam.position);
    v3("u_right", cam.right);
    v3("u_up", cam.up);
    v3("u_fwd", cam.forward);
    f1("u_pa", 1.0 / cam.focal_pixels());
    glUniform2f(glGetUniformLocation(prog, "u_size"), float(cam.width), float(cam.height));
    v3("u_sigma_t", m.sigma_t);
    glUniform1i(glGetUniformLocation(prog, "u_bounded"), m.bounded ? 1 : 0);
    v3("u_box_min", m.box_min);
    v3("u_box_max", m.box_max);
    f1("u_cutoff", s.cutoff);
    f1("u_tau", s.tail > 0 && s.reference > 0 ? s.tail * s.reference : 0.0);
    f1("u_min_cutoff", std::min(kMinTrimCutoff, s.cutoff));
    f1("u_blur", s.blur);
    // Squared in the shader: keep "infinity" finite in float.
    f1("u_exact_within", std::min(s.exact_within, 1e15));
    f1("u_multires", s.multires);
}

void set_level_uniforms(GLuint prog, int level, int target_w, int target_h) {
    glUseProgram(prog);
    glUniform1i(glGetUniformLocation(prog, "u_level"), level);
    glUniform1f(glGetUniformLocation(prog, "u_level_scale"), 1.0f / float(1 << level));
    glUniform1f(glGetUniformLocation(prog, "u_level_offset"), level ? float(kLevelMargin) : 0.0f);
    glUniform2f(glGetUniformLocation(prog, "u_target"), float(target_w), float(target_h));
}

constexpr size_t kGaussianTexels = 5, kEwaTexels = 5, kCutTexels = 8, kExactTexels = 4;

// project_splat's output as the record shaders read it (kEwaRecordVertex, kExactRecordVertex).
void pack_ewa(const SplatFootprint &f, std::vector<float> &out) {
    const double v[20] = {f.centre.x,
                          f.centre.y,
                          f.axis_x.x,
                          f.axis_x.y,
                          f.axis_y.x,
                          f.axis_y.y,
                          f.quad_centre.x,
                          f.quad_centre.y,
                          f.amp.x,
                          f.amp.y,
                          f.amp.z,
                          f.gx.x,
                          f.gx.y,
                          f.gx.z,
                          f.gy.x,
                          f.gy.y,
                          f.gy.z,
                          f.cutoff,
                          0,
                          0};
    for (double x : v) out.push_back(float(x));
}

// An EWA-cut record: the EWA record, then what the fragments need for their own segments.
void pack_cut(const SplatInstance &g, const SplatFootprint &f, const Camera &cam,
              std::vector<float> &out) {
    pack_ewa(f, out);
    dvec3 delta = dvec3(g.mean[0], g.mean[1], g.mean[2]) - cam.position;
    const double v[12] = {delta.x,   delta.y,   delta.z,   f.s0,      g.prec[0], g.prec[1],
                          g.prec[2], g.prec[3], g.prec[4], g.prec[5], f.sd,      0};
    for (double x : v) out.push_back(float(x));
}

void pack_exact(const SplatInstance &g, const SplatFootprint &f, const Camera &cam,
                std::vector<float> &out) {
    dvec3 delta = dvec3(g.mean[0], g.mean[1], g.mean[2]) - cam.position;
    const double v[16] = {f.rect_min.x, f.rect_min.y, f.rect_max.x, f.rect_max.y,
                          delta.x,      delta.y,      delta.z,      g.prec[0],
                          g.prec[1],    g.prec[2],    g.prec[3],    g.prec[4],
                          g.prec[5],    g.colour[0],  g.colour[1],  g.colour[2]};
    for (double x : v) out.push_back(float(x));
}

// Whether the quad reaches the image; if so, grows `box` (x0, y0, x1, y1 image points) by it.
bool on_screen(const SplatFootprint &f, int w, int h, glm::dvec4 &box) {
    glm::dvec2 lo(1e300), hi(-1e300);
    for (int corner = 0; corner < 4; ++corner) {
        glm::dvec2 p =
            f.quad_centre + f.cutoff * glm::dvec2(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1);
        glm::dvec2 q = f.centre + p.x * f.axis_x + p.y * f.axis_y;
        lo = glm::min(lo, q);
        hi = glm::max(hi, q);
    }
    if (!(hi.x > 0 && hi.y > 0 && lo.x < w && lo.y < h)) return false;
    box = glm::dvec4(glm::min(glm::dvec2(box.x, box.y), lo), glm::max(glm::dvec2(box.z, box.w), hi));
    return true;
}

const glm::dvec4 kEmptyBox(1e300, 1e300, -1e300, -1e300);

// llvmpipe allocates its binned scene (tens of MB at 64K splats) afresh every frame, and
// glibc returns the freed top of the heap to the kernel: the next frame then page-faults it
// all back in (8700 faults a frame at 64K splats, half the frame's CPU time). Keep it.
void keep_freed_memory() {
    static bool done = false;
    if (done) return;
    done = true;
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    mallopt(M_TOP_PAD, 64 << 20);
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
}

}  // namespace

SplatProjection parse_splat_projection(const std::string &name) {
    if (name == "auto") return SplatProjection::Auto;
    if (name == "gpu") return SplatProjection::Gpu;
    if (name == "cpu") return SplatProjection::Cpu;
    fail("unknown projection '%s' (auto, gpu, cpu)", name.c_str());
}

SplatRenderer::SplatRenderer(SplatProjection projection) : projection_(projection) {
    if (projection_ == SplatProjection::Auto) {
        const char *r = reinterpret_cast<const char *>(glGetString(GL_RENDERER));
        std::string renderer = r ? r : "";
        bool software = renderer.find("llvmpipe") != std::string::npos ||
                        renderer.find("softpipe") != std::string::npos ||
                        renderer.find("SWR") != std::string::npos;
        projection_ = software ? SplatProjection::Cpu : SplatProjection::Gpu;
    }
    keep_freed_memory();
    const std::string pre = kPrelude, grey = "#define GREY\n";
    auto with = [](const std::string &prelude, const std::string &define, const char *body) {
        // #define lines must follow #version, which opens the prelude.
        size_t eol = prelude.find('\n') + 1;
        return prelude.substr(0, eol) + define + prelude.substr(eol) + body;
    };
    const std::string cut = "#define CUT\n";
    const std::string ewa_vs[2] = {std::string(kGaussianInputs) + kCorner + kEwaVertex,
                                   std::string(kCorner) + kEwaRecordVertex};
    const std::string exact_vs[2] = {std::string(kGaussianInputs) + kCorner + kExactVertex,
                                     std::string(kCorner) + kExactRecordVertex};
    for (int p = 0; p < 2; ++p) {
        const char *e = ewa_vs[p].c_str();
        programs_[p][kEwaColour] = link(with(pre, "", e), with(pre, "", kEwaFragment), "EWA splat");
        programs_[p][kEwaGrey] =
            link(with(pre, "", e), with(pre, grey, kEwaFragment), "EWA splat (grey)");
        programs_[p][kExact] =
            link(with(pre, "", exact_vs[p].c_str()), with(pre, "", kExactFragment), "exact splat");
        programs_[p][kCutColour] =
            link(with(pre, cut, e), with(pre, cut, kEwaFragment), "EWA-cut splat");
        programs_[p][kCutGrey] =
            link(with(pre, cut, e), with(pre, cut + grey, kEwaFragment), "EWA-cut splat (grey)");
    }
    show_ = link(kShowVertex, kShowFragment, "display");
    upsample_ = link(kShowVertex, kUpsampleFragment, "upsampling");
    glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &max_texels_);
    glGenVertexArrays(1, &vao_);
    glGenVertexArrays(1, &empty_vao_);
    glGenBuffers(1, &ibo_);
    auto make = [](Records &r) {
        glGenBuffers(1, &r.buffer);
        glGenTextures(1, &r.texture);
    };
    make(gaussian_records_);
    make(exact_records_);
    for (Records &r : ewa_records_) make(r);
    for (Records &r : cut_records_) make(r);
    glBindVertexArray(vao_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_);  // part of the VAO's state
    glBindVertexArray(0);
    if (GLenum e = glGetError()) fail("GL: setting up the splat renderer failed (error 0x%04x)", e);
}

SplatRenderer::~SplatRenderer() {
    for (auto &row : programs_)
        for (unsigned p : row) glDeleteProgram(p);
    glDeleteProgram(show_);
    glDeleteProgram(upsample_);
    auto drop = [](Records &r) {
        glDeleteBuffers(1, &r.buffer);
        glDeleteTextures(1, &r.texture);
    };
    drop(gaussian_records_);
    drop(exact_records_);
    for (Records &r : ewa_records_) drop(r);
    for (Records &r : cut_records_) drop(r);
    glDeleteBuffers(1, &ibo_);
    glDeleteVertexArrays(1, &vao_);
    glDeleteVertexArrays(1, &empty_vao_);
    for (Target &t : levels_) {
        if (t.fbo) glDeleteFramebuffers(1, &t.fbo);
        if (t.texture) glDeleteTextures(1, &t.texture);
    }
}

void SplatRenderer::upload(Records &r, const std::vector<float> &data) {
    if (data.size() / 4 > size_t(max_texels_))
        fail("GL: %zu texels exceed the driver's buffer-texture limit (%d)", data.size() / 4,
             max_texels_);
    glBindBuffer(GL_TEXTURE_BUFFER, r.buffer);
    // Reallocate only to grow: fresh storage every frame costs page faults on llvmpipe.
    if (data.size() > r.capacity || r.capacity == 0) {
        r.capacity = std::max<size_t>({data.size(), 2 * r.capacity, 4});
        glBufferData(GL_TEXTURE_BUFFER, GLsizeiptr(r.capacity * sizeof(float)), nullptr,
                     GL_DYNAMIC_DRAW);
        glBindTexture(GL_TEXTURE_BUFFER, r.texture);
        glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, r.buffer);
    }
    if (!data.empty())
        glBufferSubData(GL_TEXTURE_BUFFER, 0, GLsizeiptr(data.size() * sizeof(float)), data.data());
}

void SplatRenderer::ensure_indices(size_t quads) {
    if (quads <= indexed_) return;
    size_t n = std::max(quads, 2 * indexed_);
    if (4 * n > 0xFFFFFFFFull) fail("GL: too many splats (%zu)", quads);
    std::vector<uint32_t> idx(n * 6);
    for (size_t i = 0; i < n; ++i) {  // two triangles over the quad's 4 vertices
        const uint32_t b = uint32_t(4 * i), q[6] = {b, b + 1, b + 2, b + 2, b + 1, b + 3};
        std::copy(q, q + 6, &idx[6 * i]);
    }
    glBindVertexArray(vao_);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(idx.size() * sizeof(uint32_t)), idx.data(),
                 GL_STATIC_DRAW);
    glBindVertexArray(0);
    indexed_ = n;
}

void SplatRenderer::set_gaussians(const std::vector<SplatInstance> &gs) {
    gaussians_ = gs;
    if (projection_ == SplatProjection::Gpu) {
        std::vector<float> packed(gs.size() * kGaussianTexels * 4, 0.f);
        for (size_t i = 0; i < gs.size(); ++i) {
            float *p = &packed[i * kGaussianTexels * 4];
            const SplatInstance &g = gs[i];
            std::copy(g.mean, g.mean + 3, p);
            std::copy(g.cov, g.cov + 6, p + 3);
            std::copy(g.prec, g.prec + 6, p + 9);
            std::copy(g.colour, g.colour + 3, p + 15);
        }
        upload(gaussian_records_, packed);
    }
    ensure_indices(gs.size());
    if (GLenum e = glGetError())
        fail("GL: uploading %zu Gaussians failed (error 0x%04x)", gs.size(), e);
}

void SplatRenderer::resize(int w, int h, SplatTarget target) {
    if (w == width_ && h == height_ && target == target_ && levels_[0].fbo) return;
    if (w <= 0 || h <= 0) fail("GL: bad target size %dx%d", w, h);
    GLint max_size = 0;
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
    if (w > max_size || h > max_size)
        fail("GL: %dx%d exceeds the driver's limit %d", w, h, int(max_size));
    for (int level = 0; level < kLevels; ++level) {
        Target &t = levels_[level];
        // Coarse levels cover the image plus kLevelMargin texels on each side: the cascade's
        // B-spline taps reach 2 texels out from the finer level's margin.
        int f = 1 << level;
        t.width = level ? (w + f - 1) / f + 2 * kLevelMargin : w;
        t.height = level ? (h + f - 1) / f + 2 * kLevelMargin : h;
        if (!t.fbo) glGenFramebuffers(1, &t.fbo);
        if (!t.texture) glGenTextures(1, &t.texture);
        glBindTexture(GL_TEXTURE_2D, t.texture);
        glTexImage2D(GL_TEXTURE_2D, 0, target == SplatTarget::Float32 ? GL_RGBA32F : GL_RGBA16F,
                     t.width, t.height, 0, GL_RGBA, GL_FLOAT, nullptr);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t.texture, 0);
        GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
        if (status != GL_FRAMEBUFFER_COMPLETE)
            fail("GL: float render target incomplete (0x%04x)", status);
    }
    width_ = w;
    height_ = h;
    target_ = target;
}

void SplatRenderer::bind_level(int level) {
    glBindFramebuffer(GL_FRAMEBUFFER, levels_[level].fbo);
    glViewport(0, 0, levels_[level].width, levels_[level].height);
}

void SplatRenderer::draw(unsigned program, const Records &r, size_t quads, int level,
                         const Camera &cam, const SplatMedium &medium, const SplatSettings &s) {
    if (quads == 0) return;
    bind_level(level);
    set_uniforms(program, cam, medium, s);
    set_level_uniforms(program, level, levels_[level].width, levels_[level].height);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_BUFFER, r.texture);
    glUniform1i(glGetUniformLocation(program, "u_data"), 0);
    // In batches, each flushed: llvmpipe's threads rasterise one while this thread bins the
    // next (it starts rasterising only at a flush). The draw order, and so every pixel's sum,
    // is the same.
    // Measured at 64K splats on 2 loaded cores: 8K-quad batches cut the CPU time 7%, the
    // wall time 9% (medians of 5).
    constexpr size_t kBatch = 8192;
    for (size_t first = 0; first < quads; first += kBatch) {
        size_t n = std::min(kBatch, quads - first);
        glDrawElements(GL_TRIANGLES, GLsizei(6 * n), GL_UNSIGNED_INT,
                       reinterpret_cast<const void *>(first * 6 * sizeof(uint32_t)));
        if (n < quads) glFlush();
    }
}

void SplatRenderer::upsample_levels(const bool used[], const glm::dvec4 *boxes) {
    int top = 0;  // the coarsest level drawn into
    for (int level = 1; level < kLevels; ++level)
        if (used[level]) top = level;
    // The region the coarse levels lit (image points), widened by every cascade step's
    // B-spline reach (2 texels of its level): only it is upsampled (the rest adds zero).
    glm::dvec4 region = kEmptyBox;
    if (boxes)
        for (int level = 1; level <= top; ++level)
            region = glm::dvec4(glm::min(glm::dvec2(region), glm::dvec2(boxes[level])),
                                glm::max(glm::dvec2(region.z, region.w),
                                         glm::dvec2(boxes[level].z, boxes[level].w)));
    region += glm::dvec4(-1, -1, 1, 1) * double(4 << top);
    if (boxes) glEnable(GL_SCISSOR_TEST);
    glUseProgram(upsample_);
    glBindVertexArray(empty_vao_);
    glActiveTexture(GL_TEXTURE0);
    glUniform1i(glGetUniformLocation(upsample_, "u_image"), 0);
    auto f1 = [&](const char *n, double v) {
        glUniform1f(glGetUniformLocation(upsample_, n), float(v));
    };
    // A cascade, coarsest first: each level reaches the image through every finer one.
    for (int level = top; level >= 1; --level) {
        const Target &src = levels_[level], &dst = levels_[level - 1];
        bind_level(level - 1);
        f1("u_src_scale", 1.0 / double(1 << level));
        f1("u_src_offset", kLevelMargin);
        f1("u_dst_scale", 1.0 / double(1 << (level - 1)));
        f1("u_dst_offset", level - 1 ? kLevelMargin : 0);
        glUniform2f(glGetUniformLocation(upsample_, "u_src_size"), float(src.width),
                    float(src.height));
        glUniform2f(glGetUniformLocation(upsample_, "u_dst_size"), float(dst.width),
                    float(dst.height));
        if (boxes) {
            // The region in the destination's texels, GL's rows counted from the bottom.
            const double scale = 1.0 / double(1 << (level - 1)), off = level - 1 ? kLevelMargin : 0;
            int x0 = int(std::floor(region.x * scale + off)), x1 = int(std::ceil(region.z * scale + off));
            int y0 = dst.height - int(std::ceil(region.w * scale + off));
            int y1 = dst.height - int(std::floor(region.y * scale + off));
            x0 = std::clamp(x0, 0, dst.width);
            x1 = std::clamp(x1, 0, dst.width);
            y0 = std::clamp(y0, 0, dst.height);
            y1 = std::clamp(y1, 0, dst.height);
            if (x1 <= x0 || y1 <= y0) continue;
            glScissor(x0, y0, x1 - x0, y1 - y0);
        }
        glBindTexture(GL_TEXTURE_2D, src.texture);
        glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    glDisable(GL_SCISSOR_TEST);
    glBindVertexArray(vao_);
}

void SplatRenderer::render_gpu(const Camera &cam, const SplatMedium &medium,
                               const SplatSettings &s) {
    const dvec3 &st = medium.sigma_t;
    bool grey = st.x == st.y && st.y == st.z;
    // Each level's pass draws every Gaussian; the vertex shader keeps its own level's splats.
    bool used[kLevels] = {true, false, false, false};
    int levels = s.multires > 0 ? kLevels : 1;
    for (int level = 0; level < levels; ++level) {
        used[level] = true;
        draw(programs_[0][grey ? kEwaGrey : kEwaColour], gaussian_records_, gaussians_.size(),
             level, cam, medium, s);
        if (medium.bounded)
            draw(programs_[0][grey ? kCutGrey : kCutColour], gaussian_records_, gaussians_.size(),
                 level, cam, medium, s);
    }
    draw(programs_[0][kExact], gaussian_records_, gaussians_.size(), 0, cam, medium, s);
    upsample_levels(used);
}

void SplatRenderer::render_cpu(const Camera &cam, const SplatMedium &medium,
                               const SplatSettings &s) {
    // Fixed chunks, concatenated in order: the draw order (and so the float sums of the
    // blending) does not depend on the thread count.
    constexpr size_t kChunk = 1024;
    const size_t n = gaussians_.size(), chunks = (n + kChunk - 1) / kChunk;
    for (int level = 0; level < kLevels; ++level) {
        ewa_parts_[level].resize(chunks);
        cut_parts_[level].resize(chunks);
    }
    exact_parts_.resize(chunks);
    boxes_.resize(chunks);
    tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
        for (int level = 0; level < kLevels; ++level) {
            ewa_parts_[level][c].clear();
            cut_parts_[level][c].clear();
            boxes_[c][level] = kEmptyBox;
        }
        std::vector<float> &exact = exact_parts_[c];
        exact.clear();
        for (size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
            SplatFootprint f = project_splat(cam, medium, gaussians_[i], s);
            glm::dvec4 &box = boxes_[c][splat_level(f)];
            if (f.path == SplatPath::Ewa && on_screen(f, cam.width, cam.height, box))
                pack_ewa(f, ewa_parts_[splat_level(f)][c]);
            else if (f.path == SplatPath::EwaCut && on_screen(f, cam.width, cam.height, box))
                pack_cut(gaussians_[i], f, cam, cut_parts_[splat_level(f)][c]);
            else if (f.path == SplatPath::Exact)
                pack_exact(gaussians_[i], f, cam, exact);
        }
    });
    auto concat = [chunks](std::vector<std::vector<float>> &parts, std::vector<float> &all) {
        all.clear();
        for (size_t c = 0; c < chunks; ++c) all.insert(all.end(), parts[c].begin(), parts[c].end());
    };
    const dvec3 &st = medium.sigma_t;
    bool grey = st.x == st.y && st.y == st.z;
    bool used[kLevels] = {true, false, false, false};
    size_t ewa[kLevels], cuts[kLevels], most = 0;
    last_ewa_ = 0;
    for (int level = 0; level < kLevels; ++level) {
        concat(ewa_parts_[level], ewa_all_[level]);
        concat(cut_parts_[level], cut_all_[level]);
        ewa[level] = ewa_all_[level].size() / (kEwaTexels * 4);
        cuts[level] = cut_all_[level].size() / (kCutTexels * 4);
        last_ewa_ += ewa[level] + cuts[level];
        most = std::max({most, ewa[level], cuts[level]});
        used[level] = ewa[level] + cuts[level] > 0 || level == 0;
        upload(ewa_records_[level], ewa_all_[level]);
        upload(cut_records_[level], cut_all_[level]);
    }
    concat(exact_parts_, exact_all_);
    last_exact_ = exact_all_.size() / (kExactTexels * 4);
    upload(exact_records_, exact_all_);
    ensure_indices(std::max(most, last_exact_));
    glBindVertexArray(vao_);
    for (int level = 0; level < kLevels; ++level) {
        draw(programs_[1][grey ? kEwaGrey : kEwaColour], ewa_records_[level], ewa[level], level,
             cam, medium, s);
        draw(programs_[1][grey ? kCutGrey : kCutColour], cut_records_[level], cuts[level], level,
             cam, medium, s);
    }
    draw(programs_[1][kExact], exact_records_, last_exact_, 0, cam, medium, s);
    glm::dvec4 boxes[kLevels];
    for (int level = 0; level < kLevels; ++level) {
        boxes[level] = kEmptyBox;
        for (const auto &b : boxes_) {
            boxes[level] = glm::dvec4(glm::min(glm::dvec2(boxes[level]), glm::dvec2(b[level])),
                                      glm::max(glm::dvec2(boxes[level].z, boxes[level].w),
                                               glm::dvec2(b[level].z, b[level].w)));
        }
    }
    upsample_levels(used, boxes);
}

void SplatRenderer::render(const Camera &cam, const SplatMedium &medium, const SplatSettings &s) {
    if (cam.width != width_ || cam.height != height_)
        fail("GL: camera %dx%d does not match the target %dx%d", cam.width, cam.height, width_,
             height_);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glClearColor(0, 0, 0, 0);
    for (int level = 0; level < kLevels; ++level) {
        bind_level(level);
        glClear(GL_COLOR_BUFFER_BIT);
    }
    last_ewa_ = last_exact_ = 0;
    if (gaussians_.empty()) return;
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_ADD);
    glBlendFunc(GL_ONE, GL_ONE);
    glBindVertexArray(vao_);
    if (projection_ == SplatProjection::Gpu)
        render_gpu(cam, medium, s);
    else
        render_cpu(cam, medium, s);
    glBindVertexArray(0);
    glDisable(GL_BLEND);
    if (GLenum e = glGetError()) fail("GL: drawing failed (error 0x%04x)", e);
}

Image SplatRenderer::read_image() const {
    std::vector<float> rgba(size_t(width_) * size_t(height_) * 4);
    glBindFramebuffer(GL_FRAMEBUFFER, levels_[0].fbo);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_FLOAT, rgba.data());
    Image img(width_, height_);
    for (int y = 0; y < height_; ++y) {
        const float *src =
            &rgba[size_t(height_ - 1 - y) * size_t(width_) * 4];  // GL: bottom row first
        for (int x = 0; x < width_; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y)[c] = src[size_t(x) * 4 + size_t(c)];
    }
    return img;
}

double SplatRenderer::read_fragment_count() const {
    double n = 0;
    for (const Target &t : levels_) {  // the upsampling adds no alpha
        std::vector<float> rgba(size_t(t.width) * size_t(t.height) * 4);
        glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
        glReadBuffer(GL_COLOR_ATTACHMENT0);
        glReadPixels(0, 0, t.width, t.height, GL_RGBA, GL_FLOAT, rgba.data());
        for (size_t i = 3; i < rgba.size(); i += 4) n += rgba[i];
    }
    return n;
}

void SplatRenderer::finish() const {
    glFinish();
}

void SplatRenderer::display(double scale, int fb_width, int fb_height) {
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glViewport(0, 0, fb_width, fb_height);
    glDisable(GL_BLEND);
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    glUseProgram(show_);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, levels_[0].texture);
    glUniform1i(glGetUniformLocation(show_, "u_image"), 0);
    glUniform1f(glGetUniformLocation(show_, "u_scale"), float(scale));
    glUniform2f(glGetUniformLocation(show_, "u_view"), float(fb_width), float(fb_height));
    glBindVertexArray(empty_vao_);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
}

}  // namespace vp
