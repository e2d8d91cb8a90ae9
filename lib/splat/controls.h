// The interactive camera of gmm-splat's window: orbit about a target point, or fly. Pure
// maths on top of camera.h (no window system), so it is unit-tested on its own.
#pragma once
#include <string>

#include "scene/camera.h"

namespace vp {

// A camera as gmm-splat options: --camera-pos --look-at --up --fov --size.
std::string camera_options(const Camera &cam, const glm::dvec3 &look_at);

class CameraControl {
public:
    enum class Mode { Orbit, Fly };

    // Starts from `cam` (its position, view direction and up) orbiting `target`. The orbit
    // axis is the starting camera's up vector.
    CameraControl(const Camera &cam, const glm::dvec3 &target);

    // Mouse drag by (dx, dy) pixels: orbit about the target, or turn the head in fly mode.
    void rotate(double dx, double dy);
    // Drag that moves camera and target across the view by (dx, dy) pixels.
    void pan(double dx, double dy);
    // Scroll steps: orbit moves towards the target (distance × 0.9 per step); fly changes speed.
    void zoom(double steps);
    // Fly movement for dt seconds: forward/back, right/left, up/down in {-1, 0, 1}.
    void move(double forward, double right, double up, double dt);
    void set_mode(Mode m) { mode_ = m; }
    Mode mode() const { return mode_; }
    void reset();

    Camera camera() const;  // the current view with the size and field of view last set
    void set_viewport(int width, int height);
    const glm::dvec3 &target() const { return target_; }
    double distance() const { return glm::length(target_ - position_); }
    double speed() const { return speed_; }
    // The view as gmm-splat options, to render it again headless or hand it to gmm-render.
    std::string options() const;

private:
    glm::dvec3 position_, forward_, axis_, target_;
    double vfov_;
    int width_, height_;
    double speed_;  // fly speed in units per second
    Mode mode_ = Mode::Orbit;
    Camera start_;
    glm::dvec3 start_target_;
};

}  // namespace vp
