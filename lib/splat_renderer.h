// The OpenGL 3.3 core splat renderer (algorithm.md §12.7; the maths is documented, and
// mirrored on the CPU, in splat_math.h). Needs a current context: HeadlessGl or a GLFW window.
//
// Each Gaussian is one instance of a 4-vertex triangle strip. Two passes draw all instances:
// the EWA program turns far Gaussians into quads on the eigen-axes of their projected
// covariance, the exact program draws near ones as silhouette rectangles that evaluate the
// closed-form line integral per pixel; each vertex shader drops the other pass's Gaussians.
// Both blend additively (GL_ONE, GL_ONE) into a float colour target; alpha counts overdraw.
#pragma once
#include <vector>

#include "camera.h"
#include "image.h"
#include "splat_math.h"

namespace vp {

enum class SplatTarget { Float32, Float16 };

class SplatRenderer {
public:
    SplatRenderer();  // compiles the programs; throws Error with the driver's log on failure
    ~SplatRenderer();
    SplatRenderer(const SplatRenderer &) = delete;
    SplatRenderer &operator=(const SplatRenderer &) = delete;

    void set_gaussians(const std::vector<SplatInstance> &gs);
    size_t count() const { return count_; }
    // (Re)allocates the float target when the size or format changes.
    void resize(int width, int height, SplatTarget target = SplatTarget::Float32);
    // Clears the target and draws every Gaussian. cam's size must equal the target's.
    void render(const Camera &cam, const SplatMedium &medium, const SplatSettings &s);
    // The target as an RGB image, top row first; alpha (overdraw) dropped.
    Image read_image() const;
    // Total overdraw of the last frame (the sum of the alpha channel): fragments shaded.
    double read_fragment_count() const;
    // Tone-maps the target onto the default framebuffer (the window): scale, then sRGB.
    void display(double scale, int fb_width, int fb_height);
    int width() const { return width_; }
    int height() const { return height_; }

private:
    unsigned ewa_ = 0, exact_ = 0, show_ = 0;  // programs
    unsigned vao_ = 0, vbo_ = 0, empty_vao_ = 0, fbo_ = 0, tex_ = 0;
    size_t count_ = 0;
    int width_ = 0, height_ = 0;
    SplatTarget target_ = SplatTarget::Float32;
};

}  // namespace vp
