#include <epoxy/gl.h>

#include "splat_renderer.h"

#include <cmath>
#include <cstddef>
#include <string>

#include "error.h"

namespace vp {

namespace {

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

mat3 sym(vec3 a, vec3 b) { return mat3(a.x, a.y, a.z, a.y, b.x, b.y, a.z, b.y, b.z); }

bool in_medium(vec3 p) {
    return u_bounded == 0 || (all(greaterThanEqual(p, u_box_min)) && all(lessThanEqual(p, u_box_max)));
}

vec3 optical_depth(vec3 a, vec3 b) {
    float len = length(b - a);
    if (u_bounded == 0 || len == 0.0) return u_sigma_t * len;
    vec3 d = b - a;
    float t0 = 0.0, t1 = 1.0;
    for (int i = 0; i < 3; ++i) {
        if (d[i] == 0.0) {
            if (a[i] < u_box_min[i] || a[i] > u_box_max[i]) return vec3(0.0);
            continue;
        }
        float ta = (u_box_min[i] - a[i]) / d[i], tb = (u_box_max[i] - a[i]) / d[i];
        t0 = max(t0, min(ta, tb));
        t1 = min(t1, max(ta, tb));
    }
    return t1 > t0 ? u_sigma_t * ((t1 - t0) * len) : vec3(0.0);
}

// erfcx(z) = exp(z²) erfc(z) for z >= 0: Numerical Recipes' erfcc without its exp(-z²)
// factor; fractional error below 1.2e-7.
float erfcx_pos(float z) {
    float t = 1.0 / (1.0 + 0.5 * z);
    return t * exp(-1.26551223 + t * (1.00002368 + t * (0.37409196 + t * (0.09678418 +
           t * (-0.18628806 + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 +
           t * (-0.82215223 + t * 0.17087277)))))))));
}

float log_normal_cdf(float x) {  // log Phi(x) = log(erfc(-x / sqrt 2) / 2)
    float z = -0.70710678 * x;
    if (z <= 0.0) return log(1.0 - 0.5 * erfcx_pos(-z) * exp(-z * z));
    return log(0.5 * erfcx_pos(z)) - z * z;
}

// Which pass draws this Gaussian: 0 none, 1 EWA, 2 exact (project_splat's decision).
int splat_path(vec3 delta, mat3 S, mat3 P) {
    float z = dot(delta, u_fwd);
    float z_ext = u_cutoff * sqrt(dot(u_fwd, S * u_fwd));
    if (z + z_ext <= 0.0) return 0;
    if (dot(delta, P * delta) < u_exact_within * u_exact_within || z - z_ext <= 0.0) return 2;
    return 1;
}

vec4 to_clip(vec2 q) { return vec4(2.0 * q.x / u_size.x - 1.0, 1.0 - 2.0 * q.y / u_size.y, 0.0, 1.0); }
const vec4 kCulled = vec4(2.0, 2.0, 2.0, 1.0);  // outside the clip volume
)";

const char *kInstanceInputs = R"(
layout(location = 0) in vec3 a_mean;
layout(location = 1) in vec3 a_cov0;   // Sigma xx xy xz
layout(location = 2) in vec3 a_cov1;   // Sigma yy yz zz
layout(location = 3) in vec3 a_prec0;  // Sigma^-1 xx xy xz
layout(location = 4) in vec3 a_prec1;  // Sigma^-1 yy yz zz
layout(location = 5) in vec3 a_colour; // f c (2 pi)^-1 |Sigma|^-1/2
vec2 corner() { return vec2((gl_VertexID & 1) != 0 ? 1.0 : -1.0, (gl_VertexID & 2) != 0 ? 1.0 : -1.0); }
)";

const char *kEwaVertex = R"(
out vec2 v_p;
flat out vec3 v_amp, v_gx, v_gy;
void main() {
    gl_Position = kCulled;
    v_p = vec2(0.0); v_amp = vec3(0.0); v_gx = vec3(0.0); v_gy = vec3(0.0);
    mat3 S = sym(a_cov0, a_cov1), P = sym(a_prec0, a_prec1);
    vec3 delta = a_mean - u_pos;
    if (splat_path(delta, S, P) != 1) return;
    float x = dot(delta, u_right), y = dot(delta, u_up), z = dot(delta, u_fwd);
    float s0 = length(delta);
    vec3 sigma = in_medium(a_mean) ? u_sigma_t : vec3(0.0);
    vec3 tau0 = optical_depth(u_pos, a_mean) - sigma * s0;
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
        float sg = sigma[ch];
        log_amp[ch] = -tau0[ch] - sg * s0 + 0.5 * sg * sg * s_rr +
                      log_normal_cdf((s0 - sg * v3) / sqrt(v3));
    }
    float det = a * c - b * b;
    a += u_blur;
    c += u_blur;
    float det_b = a * c - b * b;
    float theta = 0.5 * atan(2.0 * b, a - c);
    vec2 e1 = vec2(cos(theta), sin(theta)), e2 = vec2(-e1.y, e1.x);
    float l1 = a * e1.x * e1.x + 2.0 * b * e1.x * e1.y + c * e1.y * e1.y;
    float l2 = a * e2.x * e2.x + 2.0 * b * e2.x * e2.y + c * e2.y * e2.y;
    float r1 = sqrt(l1), r2 = sqrt(l2);
    float scale = sqrt(v3 * det / det_b);
    for (int ch = 0; ch < 3; ++ch) {
        vec2 shift = -sigma[ch] * k;
        v_gx[ch] = dot(e1, shift) / r1;
        v_gy[ch] = dot(e2, shift) / r2;
    }
    v_amp = a_colour * scale * exp(log_amp);
    vec2 qc = vec2(v_gx.x + v_gx.y + v_gx.z, v_gy.x + v_gy.y + v_gy.z) / 3.0;
    v_p = qc + u_cutoff * corner();
    gl_Position = to_clip(centre + v_p.x * r1 * e1 + v_p.y * r2 * e2);
}
)";

const char *kEwaFragment = R"(
in vec2 v_p;
flat in vec3 v_amp, v_gx, v_gy;
out vec4 o_colour;
void main() {
    vec3 dx = v_p.x - v_gx, dy = v_p.y - v_gy;
    o_colour = vec4(v_amp * exp(-0.5 * (dx * dx + dy * dy)), 1.0);
}
)";

const char *kExactVertex = R"(
flat out vec3 v_delta, v_prec0, v_prec1, v_colour, v_tau0, v_sigma;
flat out float v_c;
// Tangents through the camera of the cutoff ellipsoid along one image axis (tangent_range).
vec2 tangent_range(float x, float z, float sxx, float sxz, float szz, float k2) {
    float a = z * z - k2 * szz, b = x * z - k2 * sxz, c = x * x - k2 * sxx;
    float disc = sqrt(max(0.0, b * b - a * c));
    return vec2(b - disc, b + disc) / a;
}
void main() {
    gl_Position = kCulled;
    v_delta = vec3(0.0); v_prec0 = a_prec0; v_prec1 = a_prec1; v_colour = a_colour;
    v_tau0 = vec3(0.0); v_sigma = vec3(0.0); v_c = 0.0;
    mat3 S = sym(a_cov0, a_cov1), P = sym(a_prec0, a_prec1);
    vec3 delta = a_mean - u_pos;
    if (splat_path(delta, S, P) != 2) return;
    float x = dot(delta, u_right), y = dot(delta, u_up), z = dot(delta, u_fwd);
    float s_ff = dot(u_fwd, S * u_fwd);
    float k2 = u_cutoff * u_cutoff;
    vec2 lo = vec2(0.0), hi = u_size;
    if (z - u_cutoff * sqrt(s_ff) > 0.0) {
        vec2 rx = tangent_range(x, z, dot(u_right, S * u_right), dot(u_right, S * u_fwd), s_ff, k2);
        vec2 ry = tangent_range(y, z, dot(u_up, S * u_up), dot(u_up, S * u_fwd), s_ff, k2);
        lo = max(vec2(0.0), vec2(0.5 * u_size.x + rx.x / u_pa, 0.5 * u_size.y - ry.y / u_pa));
        hi = min(u_size, vec2(0.5 * u_size.x + rx.y / u_pa, 0.5 * u_size.y - ry.x / u_pa));
        if (lo.x >= hi.x || lo.y >= hi.y) return;
    }
    float s0 = length(delta);
    v_sigma = in_medium(a_mean) ? u_sigma_t : vec3(0.0);
    v_tau0 = optical_depth(u_pos, a_mean) - v_sigma * s0;
    v_delta = delta;
    v_c = dot(delta, P * delta);
    vec2 t = corner() * 0.5 + 0.5;
    gl_Position = to_clip(mix(lo, hi, t));
}
)";

const char *kExactFragment = R"(
flat in vec3 v_delta, v_prec0, v_prec1, v_colour, v_tau0, v_sigma;
flat in float v_c;
out vec4 o_colour;
void main() {
    // gl_FragCoord counts rows from the bottom; camera.h's image y grows downwards.
    vec2 s = (gl_FragCoord.xy - 0.5 * u_size) * u_pa;
    vec3 d = normalize(u_fwd + s.x * u_right + s.y * u_up);
    vec3 pd = sym(v_prec0, v_prec1) * d;
    float a = dot(d, pd), b = dot(pd, v_delta);
    vec3 beta = b - v_sigma;
    vec3 u0 = -beta * inversesqrt(2.0 * a);
    vec3 r;
    for (int ch = 0; ch < 3; ++ch) {
        float e = exp(-0.5 * v_c - v_tau0[ch]);
        if (u0[ch] >= 0.0)
            r[ch] = erfcx_pos(u0[ch]) * e;
        else
            r[ch] = 2.0 * exp(beta[ch] * beta[ch] / (2.0 * a) - 0.5 * v_c - v_tau0[ch]) -
                    erfcx_pos(-u0[ch]) * e;
    }
    o_colour = vec4(v_colour * r * (0.5 * inversesqrt(a)), 1.0);
}
)";

const char *kShowVertex = R"(#version 330 core
void main() {  // one triangle covering the viewport
    vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
    gl_Position = vec4(p, 0.0, 1.0);
}
)";

const char *kShowFragment = R"(#version 330 core
uniform sampler2D u_image;
uniform float u_scale;
out vec4 o_colour;
float srgb(float v) {
    v = clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}
void main() {
    vec3 c = texelFetch(u_image, ivec2(gl_FragCoord.xy), 0).rgb * u_scale;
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
    auto f1 = [&](const char *n, double v) { glUniform1f(glGetUniformLocation(prog, n), float(v)); };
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
    f1("u_blur", s.blur);
    // Squared in the shader: keep "infinity" finite in float.
    f1("u_exact_within", std::min(s.exact_within, 1e15));
}

}  // namespace

SplatRenderer::SplatRenderer() {
    std::string pre = kPrelude;
    ewa_ = link(pre + kInstanceInputs + kEwaVertex, pre + kEwaFragment, "EWA splat");
    exact_ = link(pre + kInstanceInputs + kExactVertex, pre + kExactFragment, "exact splat");
    show_ = link(kShowVertex, kShowFragment, "display");
    glGenVertexArrays(1, &vao_);
    glGenVertexArrays(1, &empty_vao_);
    glGenBuffers(1, &vbo_);
    glBindVertexArray(vao_);
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    const size_t offsets[6] = {offsetof(SplatInstance, mean),     offsetof(SplatInstance, cov),
                               offsetof(SplatInstance, cov) + 12, offsetof(SplatInstance, prec),
                               offsetof(SplatInstance, prec) + 12, offsetof(SplatInstance, colour)};
    for (GLuint i = 0; i < 6; ++i) {
        glEnableVertexAttribArray(i);
        glVertexAttribPointer(i, 3, GL_FLOAT, GL_FALSE, sizeof(SplatInstance),
                              reinterpret_cast<const void *>(offsets[i]));
        glVertexAttribDivisor(i, 1);
    }
    glBindVertexArray(0);
    if (GLenum e = glGetError()) fail("GL: setting up the splat renderer failed (error 0x%04x)", e);
}

SplatRenderer::~SplatRenderer() {
    glDeleteProgram(ewa_);
    glDeleteProgram(exact_);
    glDeleteProgram(show_);
    glDeleteBuffers(1, &vbo_);
    glDeleteVertexArrays(1, &vao_);
    glDeleteVertexArrays(1, &empty_vao_);
    if (fbo_) glDeleteFramebuffers(1, &fbo_);
    if (tex_) glDeleteTextures(1, &tex_);
}

void SplatRenderer::set_gaussians(const std::vector<SplatInstance> &gs) {
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(gs.size() * sizeof(SplatInstance)), gs.data(),
                 GL_STATIC_DRAW);
    count_ = gs.size();
    if (GLenum e = glGetError()) fail("GL: uploading %zu Gaussians failed (error 0x%04x)", gs.size(), e);
}

void SplatRenderer::resize(int w, int h, SplatTarget target) {
    if (w == width_ && h == height_ && target == target_ && fbo_) return;
    if (w <= 0 || h <= 0) fail("GL: bad target size %dx%d", w, h);
    GLint max_size = 0;
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
    if (w > max_size || h > max_size) fail("GL: %dx%d exceeds the driver's limit %d", w, h, int(max_size));
    if (!fbo_) glGenFramebuffers(1, &fbo_);
    if (!tex_) glGenTextures(1, &tex_);
    glBindTexture(GL_TEXTURE_2D, tex_);
    glTexImage2D(GL_TEXTURE_2D, 0, target == SplatTarget::Float32 ? GL_RGBA32F : GL_RGBA16F, w, h,
                 0, GL_RGBA, GL_FLOAT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex_, 0);
    GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) fail("GL: float render target incomplete (0x%04x)", status);
    width_ = w;
    height_ = h;
    target_ = target;
}

void SplatRenderer::render(const Camera &cam, const SplatMedium &medium, const SplatSettings &s) {
    if (cam.width != width_ || cam.height != height_)
        fail("GL: camera %dx%d does not match the target %dx%d", cam.width, cam.height, width_, height_);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glViewport(0, 0, width_, height_);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glClearColor(0, 0, 0, 0);
    glClear(GL_COLOR_BUFFER_BIT);
    if (count_ == 0) return;
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_ADD);
    glBlendFunc(GL_ONE, GL_ONE);
    glBindVertexArray(vao_);
    for (GLuint prog : {ewa_, exact_}) {
        set_uniforms(prog, cam, medium, s);
        glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, GLsizei(count_));
    }
    glBindVertexArray(0);
    glDisable(GL_BLEND);
    if (GLenum e = glGetError()) fail("GL: drawing failed (error 0x%04x)", e);
}

Image SplatRenderer::read_image() const {
    std::vector<float> rgba(size_t(width_) * size_t(height_) * 4);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_FLOAT, rgba.data());
    Image img(width_, height_);
    for (int y = 0; y < height_; ++y) {
        const float *src = &rgba[size_t(height_ - 1 - y) * size_t(width_) * 4];  // GL: bottom row first
        for (int x = 0; x < width_; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y)[c] = src[size_t(x) * 4 + size_t(c)];
    }
    return img;
}

double SplatRenderer::read_fragment_count() const {
    std::vector<float> rgba(size_t(width_) * size_t(height_) * 4);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_FLOAT, rgba.data());
    double n = 0;
    for (size_t i = 3; i < rgba.size(); i += 4) n += rgba[i];
    return n;
}

void SplatRenderer::display(double scale, int fb_width, int fb_height) {
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glViewport(0, 0, fb_width, fb_height);
    glDisable(GL_BLEND);
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    glUseProgram(show_);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, tex_);
    glUniform1i(glGetUniformLocation(show_, "u_image"), 0);
    glUniform1f(glGetUniformLocation(show_, "u_scale"), float(scale));
    glBindVertexArray(empty_vao_);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
}

}  // namespace vp
