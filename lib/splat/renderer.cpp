#include <epoxy/gl.h>

#include "splat/renderer.h"

#include "splat/shaders.h"

#include <chrono>
#include <cmath>
#include <cstddef>
#include <string>

#include <tbb/parallel_for.h>

#include "util/error.h"

namespace vp {

namespace {

// Texels around a coarse level's image: the upsampling cascade's B-spline taps reach two texels
// beyond a finer level's own margin.
constexpr int kLevelMargin = 3;

using namespace glsl;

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
    auto v3 = [&](const char *n, const glm::dvec3 &v) {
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

constexpr size_t kGaussianTexels = 5, kLocalTexels = 2, kEwaTexels = 5, kCutTexels = 9, kExactTexels = 5;

// project_splat's output as the record shaders read it (kEwaRecordVertex, kExactRecordVertex).
void pack_ewa(const SplatFootprint &f, std::vector<float> &out) {
    const double v[20] = {f.centre.x, f.centre.y,      f.axis_x.x,      f.axis_x.y, f.axis_y.x,
                          f.axis_y.y, f.quad_centre.x, f.quad_centre.y, f.amp.x,    f.amp.y,
                          f.amp.z,    f.gx.x,          f.gx.y,          f.gx.z,     f.gy.x,
                          f.gy.y,     f.gy.z,          f.cutoff,        0,          0};
    for (double x : v) out.push_back(float(x));
}

// An EWA-cut record: the EWA record, then what the fragments need for their own segments
// (sigma: the medium's, or the Gaussian's SplatLocal one in a grid).
void pack_cut(const SplatInstance &g, const SplatFootprint &f, const Camera &cam, const glm::dvec3 &sigma,
              std::vector<float> &out) {
    pack_ewa(f, out);
    glm::dvec3 delta = glm::dvec3(g.mean[0], g.mean[1], g.mean[2]) - cam.position;
    const double v[16] = {delta.x,   delta.y,   delta.z, f.s0, g.prec[0], g.prec[1], g.prec[2], g.prec[3],
                          g.prec[4], g.prec[5], f.sd,    0,    sigma.x,   sigma.y,   sigma.z,   0};
    for (double x : v) out.push_back(float(x));
}

// In a grid medium the colour carries the SplatLocal's transmittance factor.
void pack_exact(const SplatInstance &g, const SplatFootprint &f, const Camera &cam, const glm::dvec3 &sigma,
                const SplatLocal *local, std::vector<float> &out) {
    glm::dvec3 delta = glm::dvec3(g.mean[0], g.mean[1], g.mean[2]) - cam.position;
    glm::dvec3 colour(g.colour[0], g.colour[1], g.colour[2]);
    if (local) colour *= glm::exp(local->log_att);
    const double v[20] = {f.rect_min.x, f.rect_min.y, f.rect_max.x, f.rect_max.y, delta.x,
                          delta.y,      delta.z,      g.prec[0],    g.prec[1],    g.prec[2],
                          g.prec[3],    g.prec[4],    g.prec[5],    colour.x,     colour.y,
                          colour.z,     sigma.x,      sigma.y,      sigma.z,      0};
    for (double x : v) out.push_back(float(x));
}

// Whether the quad reaches the image; if so, grows `box` (x0, y0, x1, y1 image points) by it.
bool on_screen(const SplatFootprint &f, int w, int h, glm::dvec4 &box) {
    glm::dvec2 lo(1e300), hi(-1e300);
    for (int corner = 0; corner < 4; ++corner) {
        glm::dvec2 p = f.quad_centre + f.cutoff * glm::dvec2(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1);
        glm::dvec2 q = f.centre + p.x * f.axis_x + p.y * f.axis_y;
        lo = glm::min(lo, q);
        hi = glm::max(hi, q);
    }
    if (!(hi.x > 0 && hi.y > 0 && lo.x < w && lo.y < h)) return false;
    box = glm::dvec4(glm::min(glm::dvec2(box.x, box.y), lo), glm::max(glm::dvec2(box.z, box.w), hi));
    return true;
}

const glm::dvec4 kEmptyBox(1e300, 1e300, -1e300, -1e300);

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
    const std::string pre = kPrelude, grey = "#define GREY\n";
    auto with = [](const std::string &prelude, const std::string &define, const char *body) {
        // #define lines must follow #version, which opens the prelude.
        size_t eol = prelude.find('\n') + 1;
        return prelude.substr(0, eol) + define + prelude.substr(eol) + body;
    };
    const std::string cut = "#define CUT\n";
    const std::string ewa_vs[2] = {std::string(kGaussianInputs) + kCorner + kEwaVaryings + kEwaVertex,
                                   std::string(kCorner) + kEwaVaryings + kEwaRecordVertex};
    const std::string exact_vs[2] = {std::string(kGaussianInputs) + kCorner + kExactVertex,
                                     std::string(kCorner) + kExactRecordVertex};
    for (int p = 0; p < 2; ++p) {
        const char *e = ewa_vs[p].c_str();
        programs_[p][kEwaColour] = link(with(pre, "", e), with(pre, "", kEwaFragment), "EWA splat");
        programs_[p][kEwaGrey] = link(with(pre, "", e), with(pre, grey, kEwaFragment), "EWA splat (grey)");
        programs_[p][kExact] =
            link(with(pre, "", exact_vs[p].c_str()), with(pre, "", kExactFragment), "exact splat");
        programs_[p][kCutColour] = link(with(pre, cut, e), with(pre, cut, kEwaFragment), "EWA-cut splat");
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
    make(local_records_);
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
    drop(local_records_);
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
        fail("GL: %zu texels exceed the driver's buffer-texture limit (%d)", data.size() / 4, max_texels_);
    glBindBuffer(GL_TEXTURE_BUFFER, r.buffer);
    // Reallocate only to grow: fresh storage every frame costs page faults on llvmpipe.
    if (data.size() > r.capacity || r.capacity == 0) {
        r.capacity = std::max<size_t>({data.size(), 2 * r.capacity, 4});
        glBufferData(GL_TEXTURE_BUFFER, GLsizeiptr(r.capacity * sizeof(float)), nullptr, GL_DYNAMIC_DRAW);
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
    if (GLenum e = glGetError()) fail("GL: uploading %zu Gaussians failed (error 0x%04x)", gs.size(), e);
}

void SplatRenderer::resize(int w, int h, SplatTarget target) {
    if (w == width_ && h == height_ && target == target_ && levels_[0].fbo) return;
    if (w <= 0 || h <= 0) fail("GL: bad target size %dx%d", w, h);
    GLint max_size = 0;
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
    if (w > max_size || h > max_size) fail("GL: %dx%d exceeds the driver's limit %d", w, h, int(max_size));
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
        glTexImage2D(GL_TEXTURE_2D, 0, target == SplatTarget::Float32 ? GL_RGBA32F : GL_RGBA16F, t.width,
                     t.height, 0, GL_RGBA, GL_FLOAT, nullptr);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t.texture, 0);
        GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
        if (status != GL_FRAMEBUFFER_COMPLETE) fail("GL: float render target incomplete (0x%04x)", status);
    }
    width_ = w;
    height_ = h;
    target_ = target;
}

void SplatRenderer::bind_level(int level) {
    glBindFramebuffer(GL_FRAMEBUFFER, levels_[level].fbo);
    glViewport(0, 0, levels_[level].width, levels_[level].height);
}

void SplatRenderer::draw(unsigned program, const Records &r, size_t quads, int level, const Camera &cam,
                         const SplatMedium &medium, const SplatSettings &s) {
    if (quads == 0) return;
    bind_level(level);
    set_uniforms(program, cam, medium, s);
    set_level_uniforms(program, level, levels_[level].width, levels_[level].height);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_BUFFER, r.texture);
    glUniform1i(glGetUniformLocation(program, "u_data"), 0);
    // GPU projection in a grid medium: the Gaussians' SplatLocals of this frame.
    const bool grid = projection_ == SplatProjection::Gpu && medium.grid;
    glUniform1i(glGetUniformLocation(program, "u_grid"), grid ? 1 : 0);
    if (grid) {
        glActiveTexture(GL_TEXTURE1);
        glBindTexture(GL_TEXTURE_BUFFER, local_records_.texture);
        glUniform1i(glGetUniformLocation(program, "u_local"), 1);
        glActiveTexture(GL_TEXTURE0);
    }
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
            region = glm::dvec4(
                glm::min(glm::dvec2(region), glm::dvec2(boxes[level])),
                glm::max(glm::dvec2(region.z, region.w), glm::dvec2(boxes[level].z, boxes[level].w)));
    region += glm::dvec4(-1, -1, 1, 1) * double(4 << top);
    if (boxes) glEnable(GL_SCISSOR_TEST);
    glUseProgram(upsample_);
    glBindVertexArray(empty_vao_);
    glActiveTexture(GL_TEXTURE0);
    glUniform1i(glGetUniformLocation(upsample_, "u_image"), 0);
    auto f1 = [&](const char *n, double v) { glUniform1f(glGetUniformLocation(upsample_, n), float(v)); };
    // A cascade, coarsest first: each level reaches the image through every finer one.
    for (int level = top; level >= 1; --level) {
        const Target &src = levels_[level], &dst = levels_[level - 1];
        bind_level(level - 1);
        f1("u_src_scale", 1.0 / double(1 << level));
        f1("u_src_offset", kLevelMargin);
        f1("u_dst_scale", 1.0 / double(1 << (level - 1)));
        f1("u_dst_offset", level - 1 ? kLevelMargin : 0);
        glUniform2f(glGetUniformLocation(upsample_, "u_src_size"), float(src.width), float(src.height));
        glUniform2f(glGetUniformLocation(upsample_, "u_dst_size"), float(dst.width), float(dst.height));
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

void SplatRenderer::render_gpu(const Camera &cam, const SplatMedium &medium, const SplatSettings &s) {
    if (medium.grid) {
        std::vector<float> packed(locals_.size() * kLocalTexels * 4, 0.f);
        for (size_t i = 0; i < locals_.size(); ++i) {
            float *p = &packed[i * kLocalTexels * 4];
            for (int c = 0; c < 3; ++c) {
                p[c] = float(locals_[i].sigma[c]);
                p[3 + c] = float(locals_[i].log_att[c]);
            }
        }
        upload(local_records_, packed);
    }
    const glm::dvec3 &st = medium.sigma_t;
    bool grey = st.x == st.y && st.y == st.z;
    // Each level's pass draws every Gaussian; the vertex shader keeps its own level's splats.
    bool used[kLevels] = {true, false, false, false};
    int levels = s.multires > 0 ? kLevels : 1;
    for (int level = 0; level < levels; ++level) {
        used[level] = true;
        draw(programs_[0][grey ? kEwaGrey : kEwaColour], gaussian_records_, gaussians_.size(), level, cam,
             medium, s);
        if (medium.bounded)
            draw(programs_[0][grey ? kCutGrey : kCutColour], gaussian_records_, gaussians_.size(), level, cam,
                 medium, s);
    }
    draw(programs_[0][kExact], gaussian_records_, gaussians_.size(), 0, cam, medium, s);
    upsample_levels(used);
}

void SplatRenderer::render_cpu(const Camera &cam, const SplatMedium &medium, const SplatSettings &s) {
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
            const SplatLocal *local = locals_.empty() ? nullptr : &locals_[i];
            const glm::dvec3 &sigma = local ? local->sigma : medium.sigma_t;
            SplatFootprint f = project_splat(cam, medium, gaussians_[i], s, local);
            glm::dvec4 &box = boxes_[c][splat_level(f)];
            if (f.path == SplatPath::Ewa && on_screen(f, cam.width, cam.height, box))
                pack_ewa(f, ewa_parts_[splat_level(f)][c]);
            else if (f.path == SplatPath::EwaCut && on_screen(f, cam.width, cam.height, box))
                pack_cut(gaussians_[i], f, cam, sigma, cut_parts_[splat_level(f)][c]);
            else if (f.path == SplatPath::Exact)
                pack_exact(gaussians_[i], f, cam, sigma, local, exact);
        }
    });
    auto concat = [chunks](std::vector<std::vector<float>> &parts, std::vector<float> &all) {
        all.clear();
        for (size_t c = 0; c < chunks; ++c) all.insert(all.end(), parts[c].begin(), parts[c].end());
    };
    const glm::dvec3 &st = medium.sigma_t;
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
        draw(programs_[1][grey ? kEwaGrey : kEwaColour], ewa_records_[level], ewa[level], level, cam, medium,
             s);
        draw(programs_[1][grey ? kCutGrey : kCutColour], cut_records_[level], cuts[level], level, cam, medium,
             s);
    }
    draw(programs_[1][kExact], exact_records_, last_exact_, 0, cam, medium, s);
    glm::dvec4 boxes[kLevels];
    for (int level = 0; level < kLevels; ++level) {
        boxes[level] = kEmptyBox;
        for (const auto &b : boxes_) {
            boxes[level] = glm::dvec4(
                glm::min(glm::dvec2(boxes[level]), glm::dvec2(b[level])),
                glm::max(glm::dvec2(boxes[level].z, boxes[level].w), glm::dvec2(b[level].z, b[level].w)));
        }
    }
    upsample_levels(used, boxes);
}

void SplatRenderer::render(const Camera &cam, const SplatMedium &medium, const SplatSettings &s) {
    if (cam.width != width_ || cam.height != height_)
        fail("GL: camera %dx%d does not match the target %dx%d", cam.width, cam.height, width_, height_);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glClearColor(0, 0, 0, 0);
    for (int level = 0; level < kLevels; ++level) {
        bind_level(level);
        glClear(GL_COLOR_BUFFER_BIT);
    }
    last_ewa_ = last_exact_ = 0;
    last_local_ms_ = 0;
    if (gaussians_.empty()) return;
    if (medium.grid) {
        // The grid's transmittance to every Gaussian, for this eye (splat_local).
        const auto t0 = std::chrono::steady_clock::now();
        locals_ = splat_locals(cam.position, medium, gaussians_);
        last_local_ms_ =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    } else {
        locals_.clear();
    }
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
        const float *src = &rgba[size_t(height_ - 1 - y) * size_t(width_) * 4];  // GL: bottom row first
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

void SplatRenderer::finish() const { glFinish(); }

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
