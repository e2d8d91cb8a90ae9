#include "splat/controls.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "util/error.h"

namespace vp {

namespace {
constexpr double kRadiansPerPixel = 0.005;
constexpr double kMinPoleAngle = 0.01;  // radians kept between the view and the orbit axis

glm::dvec3 rotate_about(const glm::dvec3 &v, const glm::dvec3 &axis, double angle) {
    return glm::dvec3(glm::rotate(glm::dmat4(1.0), angle, axis) * glm::dvec4(v, 0.0));
}

// Turns `dir` about `axis` by yaw and about the side vector by pitch, keeping it off the poles.
glm::dvec3 turn(const glm::dvec3 &dir, const glm::dvec3 &axis, double yaw, double pitch) {
    glm::dvec3 d = rotate_about(dir, axis, yaw);
    double polar = std::acos(std::clamp(glm::dot(d, axis), -1.0, 1.0));
    double target = std::clamp(polar - pitch, kMinPoleAngle, M_PI - kMinPoleAngle);
    glm::dvec3 side = glm::cross(d, axis);
    if (glm::length(side) < 1e-12) return d;
    return glm::normalize(rotate_about(d, glm::normalize(side), polar - target));
}
}  // namespace

CameraControl::CameraControl(const Camera &cam, const glm::dvec3 &target)
    : position_(cam.position),
      forward_(cam.forward),
      axis_(cam.up),
      target_(target),
      vfov_(cam.vfov_degrees),
      width_(cam.width),
      height_(cam.height),
      start_(cam),
      start_target_(target) {
    speed_ = std::max(distance(), 1e-6);
}

void CameraControl::reset() {
    Mode m = mode_;
    int w = width_, h = height_;
    *this = CameraControl(start_, start_target_);
    mode_ = m;
    set_viewport(w, h);
}

void CameraControl::set_viewport(int width, int height) {
    if (width > 0 && height > 0) {
        width_ = width;
        height_ = height;
    }
}

void CameraControl::rotate(double dx, double dy) {
    double yaw = -dx * kRadiansPerPixel, pitch = -dy * kRadiansPerPixel;
    if (mode_ == Mode::Orbit) {
        // Turn the view and carry the camera round the target with it.
        double dist = distance();
        forward_ = turn(forward_, axis_, yaw, pitch);
        position_ = target_ - dist * forward_;
    } else {
        double dist = distance();
        forward_ = turn(forward_, axis_, yaw, pitch);
        target_ = position_ + dist * forward_;
    }
}

void CameraControl::pan(double dx, double dy) {
    Camera c = camera();
    double scale = distance() / c.focal_pixels();
    glm::dvec3 shift = (-dx * c.right + dy * c.up) * scale;
    position_ += shift;
    target_ += shift;
}

void CameraControl::zoom(double steps) {
    if (mode_ == Mode::Orbit) {
        double dist = distance() * std::pow(0.9, steps);
        position_ = target_ - std::max(dist, 1e-9) * forward_;
    } else {
        speed_ *= std::pow(1.25, steps);
    }
}

void CameraControl::move(double f, double r, double u, double dt) {
    Camera c = camera();
    glm::dvec3 step = (f * c.forward + r * c.right + u * axis_) * (speed_ * dt);
    position_ += step;
    target_ += step;
}

Camera CameraControl::camera() const {
    return Camera(position_, position_ + forward_, axis_, vfov_, width_, height_);
}

std::string camera_options(const Camera &c, const glm::dvec3 &look) {
    return strprintf(
        "--camera-pos %.9g,%.9g,%.9g --look-at %.9g,%.9g,%.9g --up %.9g,%.9g,%.9g "
        "--fov %.9g --size %dx%d",
        c.position.x, c.position.y, c.position.z, look.x, look.y, look.z, c.up.x, c.up.y, c.up.z,
        c.vfov_degrees, c.width, c.height);
}

std::string CameraControl::options() const {
    Camera c = camera();
    c.up = axis_;  // the orbit axis is the up hint that rebuilds this view
    return camera_options(c, position_ + forward_ * distance());
}

}  // namespace vp
