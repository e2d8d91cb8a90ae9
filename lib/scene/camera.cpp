#include "scene/camera.h"

#include <cmath>

#include "util/error.h"

namespace vp {

Camera::Camera(const glm::dvec3 &pos, const glm::dvec3 &look_at, const glm::dvec3 &up_hint, double vfov,
               int w, int h)
    : position(pos), vfov_degrees(vfov), width(w), height(h) {
    if (w <= 0 || h <= 0) fail("camera resolution must be positive (got %dx%d)", w, h);
    if (!(vfov > 0 && vfov < 180)) fail("camera fov must lie in (0, 180) degrees (got %g)", vfov);
    glm::dvec3 f = look_at - pos;
    if (glm::length(f) == 0) fail("camera position and look_at coincide");
    forward = glm::normalize(f);
    glm::dvec3 r = glm::cross(forward, up_hint);
    if (glm::length(r) < 1e-9) fail("camera up vector is parallel to the view direction");
    right = glm::normalize(r);
    up = glm::cross(right, forward);
    tan_half_ = std::tan(vfov * 3.14159265358979323846 / 360.0);
    pixel_angle_ = 2 * tan_half_ / h;
}

Ray Camera::ray(double x, double y) const {
    double sx = (x - 0.5 * width) * pixel_angle_;
    double sy = (0.5 * height - y) * pixel_angle_;
    return {position, glm::normalize(forward + sx * right + sy * up)};
}

bool Camera::project(const glm::dvec3 &p, double &x, double &y, double &depth) const {
    glm::dvec3 d = p - position;
    depth = glm::dot(d, forward);
    if (depth <= 0) return false;
    x = 0.5 * width + glm::dot(d, right) / (depth * pixel_angle_);
    y = 0.5 * height - glm::dot(d, up) / (depth * pixel_angle_);
    return true;
}

}  // namespace vp
