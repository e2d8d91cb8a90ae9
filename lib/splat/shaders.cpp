#include "splat/shaders.h"

namespace vp {
namespace glsl {

// Uniforms and helpers shared by both splat programs. Every formula here is the float mirror
// of splat/math.cpp; keep them in step.
extern const char *const kPrelude = R"(#version 330 core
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

// GPU projection: the Gaussians themselves, five RGBA32F texels each (set_gaussians), and in a
// grid medium (u_grid != 0) their SplatLocals of the frame, two texels each (sigma, log_att).
extern const char *const kGaussianInputs = R"(
uniform samplerBuffer u_data, u_local;
uniform int u_grid;
vec3 a_mean, a_colour, a_sigma, a_att;
mat3 a_S, a_P;
void fetch_gaussian() {
    a_sigma = u_sigma_t;
    a_att = vec3(0.0);
    if (u_grid != 0) {
        vec4 l0 = texelFetch(u_local, (gl_VertexID >> 2) * 2), l1 = texelFetch(u_local, (gl_VertexID >> 2) * 2 + 1);
        a_sigma = l0.xyz;
        a_att = vec3(l0.w, l1.xy);
    }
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

extern const char *const kCorner = R"(
vec2 corner() { return vec2((gl_VertexID & 1) != 0 ? 1.0 : -1.0, (gl_VertexID & 2) != 0 ? 1.0 : -1.0); }
)";

// What both EWA vertex stages (GPU and CPU projection) hand the fragment stage.
extern const char *const kEwaVaryings = R"(
out vec2 v_p;
flat out vec3 v_amp, v_gx, v_gy;
#ifdef CUT
out vec3 v_dir;
flat out vec3 v_delta, v_prec0, v_prec1, v_sigma;
flat out float v_s0, v_sd;
#endif
)";

extern const char *const kEwaVertex = R"(
#ifdef CUT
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
        float sg = a_sigma[ch], m = s0 - sg * v3, sd = sqrt(v3);
        log_amp[ch] = 0.5 * sg * sg * s_rr;  // EWA cut: the fragments do the segment's part
#ifndef CUT
        log_amp[ch] += -sg * (s0 - t_in) + log_normal_mass((t_in - m) / sd, (t_out - m) / sd);
#endif
        if (u_grid != 0) log_amp[ch] += a_att[ch];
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
        vec2 shift = -a_sigma[ch] * k;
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
    v_sigma = a_sigma;
#endif
}
)";

extern const char *const kEwaFragment = R"(
in vec2 v_p;
flat in vec3 v_amp, v_gx, v_gy;
#ifdef CUT
in vec3 v_dir;
flat in vec3 v_delta, v_prec0, v_prec1, v_sigma;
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
    float sh = v_sigma.x * v_sd;
    value *= exp(-v_sigma.x * (v_s0 - t0)) * (normal_cdf(z_out + sh) - normal_cdf(z_in + sh));
#else
    for (int ch = 0; ch < 3; ++ch) {
        float sh = v_sigma[ch] * v_sd;
        value[ch] *= exp(-v_sigma[ch] * (v_s0 - t0)) * (normal_cdf(z_out + sh) - normal_cdf(z_in + sh));
    }
#endif
#endif
    o_colour = vec4(value, 1.0);
}
)";

// CPU projection: the records project_splat's footprints were packed into (render_cpu).
extern const char *const kEwaRecordVertex = R"(
uniform samplerBuffer u_data;
#ifdef CUT
const int kTexels = 9;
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
    vec4 t7 = texelFetch(u_data, base + 7), t8 = texelFetch(u_data, base + 8);
    v_dir = ray_direction(q);
    v_sigma = t8.xyz;
    v_delta = t5.xyz;
    v_s0 = t5.w;
    v_prec0 = t6.xyz;
    v_prec1 = vec3(t6.w, t7.xy);
    v_sd = t7.z;
#endif
}
)";

extern const char *const kExactRecordVertex = R"(
uniform samplerBuffer u_data;
flat out vec3 v_delta, v_prec0, v_prec1, v_colour, v_sigma;
void main() {
    int base = (gl_VertexID >> 2) * 5;
    vec4 t0 = texelFetch(u_data, base), t1 = texelFetch(u_data, base + 1);
    vec4 t2 = texelFetch(u_data, base + 2), t3 = texelFetch(u_data, base + 3);
    v_sigma = texelFetch(u_data, base + 4).xyz;
    v_delta = t1.xyz;
    v_prec0 = vec3(t1.w, t2.xy);
    v_prec1 = vec3(t2.zw, t3.x);
    v_colour = t3.yzw;
    gl_Position = to_clip(mix(t0.xy, t0.zw, corner() * 0.5 + 0.5));
}
)";

extern const char *const kExactVertex = R"(
flat out vec3 v_delta, v_prec0, v_prec1, v_colour, v_sigma;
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
    v_prec1 = vec3(P[1][1], P[1][2], P[2][2]); v_colour = a_colour; v_sigma = a_sigma;
    if (u_grid != 0) v_colour *= exp(a_att);  // the grid's transmittance at the mean (SplatLocal)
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

extern const char *const kExactFragment = R"(
flat in vec3 v_delta, v_prec0, v_prec1, v_colour, v_sigma;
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
        float sg = v_sigma[ch], ts = tb - sg / a;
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

extern const char *const kShowVertex = R"(#version 330 core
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
extern const char *const kUpsampleFragment = R"(#version 330 core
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

extern const char *const kShowFragment = R"(#version 330 core
uniform sampler2D u_image;
uniform float u_scale;
uniform vec2 u_view;  // the window's size in pixels
out vec4 o_colour;
float srgb(float v) {
    v = clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}
// The float mirror of io/image.cpp's tone_map (keep them in step): linear to the knee, then a
// shoulder applied to the largest channel, the others scaled with it (the hue is kept), and the
// luminance that leaves short given back as white. The window then shows what the PNGs hold.
const float kKnee = 0.8;
float shoulder(float x) { return x <= kKnee ? x : kKnee + (1.0 - kKnee) * (1.0 - exp(-(x - kKnee) / (1.0 - kKnee))); }
vec3 tone_map(vec3 c) {
    const vec3 kLum = vec3(0.2126, 0.7152, 0.0722);
    c = max(c, vec3(0.0));
    float m = max(c.r, max(c.g, c.b));
    if (m <= kKnee) return c;
    float lum = dot(kLum, c);
    c *= shoulder(m) / m;
    float have = dot(kLum, c), want = shoulder(lum);
    if (want > have && have < 1.0) c += min(1.0, (want - have) / (1.0 - have)) * (vec3(1.0) - c);
    return c;
}
void main() {
    // Same size: exact texel centres. A smaller target (the window's preview while the view
    // moves) is stretched with bilinear filtering.
    vec3 c = tone_map(texture(u_image, gl_FragCoord.xy / u_view).rgb * u_scale);
    o_colour = vec4(srgb(c.r), srgb(c.g), srgb(c.b), 1.0);
}
)";

}  // namespace glsl
}  // namespace vp
