// The OpenGL 3.3 core splat renderer (docs/method.md §20, the renderer §13.8; the maths is documented, and
// mirrored on the CPU, in splat_math.h). Needs a current context: HeadlessGl or a GLFW window.
//
// Every splat is a quad (4 vertices, 2 triangles of one shared element buffer) that reads its
// record from a buffer texture by gl_VertexID / 4. Two passes blend additively (GL_ONE,
// GL_ONE) into a float colour target, whose alpha counts the fragments shaded: EWA splats
// (far Gaussians: a quad on the eigen-axes of the projected covariance) and exact splats
// (near Gaussians: a silhouette rectangle evaluating the closed-form line integral per pixel),
// and EWA splats a box medium's face cuts, whose fragments each integrate their own ray's
// medium segment.
//
// Large EWA splats are drawn into coarser targets (1/2, 1/4, 1/8 resolution; see
// SplatSettings::multires), less the blur of the cubic B-spline upsampling cascade that adds
// them back (1/8 into 1/4 into 1/2 into the image). Quads are drawn in flushed batches so that
// llvmpipe rasterises one while the next is binned.
//
// The footprints are computed either in the vertex shader (GPU projection: the GLSL mirror of
// project_splat, what a GPU does best), or on the CPU with TBB by project_splat itself (CPU
// projection: for llvmpipe, whose vertex stage runs on one thread and would repeat the work
// for each of a quad's 4 vertices). Auto picks CPU for software renderers.
#pragma once
#include <array>
#include <vector>

#include "scene/camera.h"
#include "io/image.h"
#include "splat/math.h"

namespace vp {

enum class SplatTarget { Float32, Float16 };
enum class SplatProjection { Auto, Gpu, Cpu };
SplatProjection parse_splat_projection(const std::string &name);  // "auto", "gpu", "cpu"

class SplatRenderer {
public:
    // Compiles the programs; throws Error with the driver's log on failure.
    explicit SplatRenderer(SplatProjection projection = SplatProjection::Auto);
    ~SplatRenderer();
    SplatRenderer(const SplatRenderer &) = delete;
    SplatRenderer &operator=(const SplatRenderer &) = delete;

    SplatProjection projection() const { return projection_; }  // never Auto
    void set_gaussians(const std::vector<SplatInstance> &gs);
    size_t count() const { return gaussians_.size(); }
    // (Re)allocates the float target when the size or format changes.
    void resize(int width, int height, SplatTarget target = SplatTarget::Float32);
    // Clears the target and draws every Gaussian. cam's size must equal the target's.
    void render(const Camera &cam, const SplatMedium &medium, const SplatSettings &s);
    // Splats drawn by the last render (CPU projection only: the GPU culls in its shaders).
    size_t last_ewa() const { return last_ewa_; }
    size_t last_exact() const { return last_exact_; }
    // Milliseconds the last render spent on the grid's per-splat transmittance (splat_locals;
    // 0 in a homogeneous medium).
    double last_local_ms() const { return last_local_ms_; }
    // The target as an RGB image, top row first; alpha (overdraw) dropped.
    Image read_image() const;
    // Total overdraw of the last frame (the sum of the alpha channel): fragments shaded.
    double read_fragment_count() const;
    // Tone-maps the target onto the default framebuffer (the window): scale, then sRGB; a
    // target smaller than the window is stretched bilinearly.
    void display(double scale, int fb_width, int fb_height);
    void finish() const;  // glFinish: wait for the frame (timing)
    int width() const { return width_; }
    int height() const { return height_; }

private:
    struct Records {  // a buffer object viewed as an RGBA32F buffer texture
        unsigned buffer = 0, texture = 0;
        size_t capacity = 0;  // floats allocated
    };
    struct Target {  // a float colour target: the image (level 0) or a coarser level
        unsigned fbo = 0, texture = 0;
        int width = 0, height = 0;
    };
    void upload(Records &r, const std::vector<float> &data);
    void draw(unsigned program, const Records &r, size_t quads, int level, const Camera &cam,
              const SplatMedium &medium, const SplatSettings &s);
    void ensure_indices(size_t quads);
    void bind_level(int level);
    // boxes: each level's lit region (x0, y0, x1, y1 image points; CPU projection), or null
    // for the whole image.
    void upsample_levels(const bool used[], const glm::dvec4 *boxes = nullptr);
    void render_gpu(const Camera &cam, const SplatMedium &medium, const SplatSettings &s);
    void render_cpu(const Camera &cam, const SplatMedium &medium, const SplatSettings &s);

    static constexpr int kLevels = kMaxSplatLevel + 1;
    SplatProjection projection_;
    // Programs: [GPU projection, CPU projection] x [EWA, exact, EWA cut; colour or grey media].
    enum { kEwaColour, kEwaGrey, kExact, kCutColour, kCutGrey, kPrograms };
    unsigned programs_[2][kPrograms] = {};
    unsigned show_ = 0, upsample_ = 0;
    unsigned vao_ = 0, ibo_ = 0, empty_vao_ = 0;
    Target levels_[kLevels];
    Records gaussian_records_, local_records_, ewa_records_[kLevels], cut_records_[kLevels], exact_records_;
    std::vector<SplatInstance> gaussians_;
    std::vector<SplatLocal> locals_;  // the last frame's, in a grid medium
    // CPU projection's per-chunk records and their concatenation, kept between frames.
    std::vector<std::vector<float>> ewa_parts_[kLevels], cut_parts_[kLevels], exact_parts_;
    std::vector<float> ewa_all_[kLevels], cut_all_[kLevels], exact_all_;
    std::vector<std::array<glm::dvec4, kLevels>> boxes_;  // per chunk and level: lit region
    size_t indexed_ = 0, last_ewa_ = 0, last_exact_ = 0;
    double last_local_ms_ = 0;
    int max_texels_ = 0;
    int width_ = 0, height_ = 0;
    SplatTarget target_ = SplatTarget::Float32;
};

}  // namespace vp
