// The pinhole camera shared by gmm-render, gmm-splat and every test that compares them, so
// images line up pixel for pixel.
//
// Conventions: right-handed world; forward = normalize(look_at - position),
// right = normalize(cross(forward, up)), true up = cross(right, forward). Pixel (i, j) has
// column i from the left and row j from the top; its centre is (i + 0.5, j + 0.5). The
// vertical field of view spans the image height; pixels are square.
#pragma once
#include <glm/glm.hpp>

namespace vp {

struct Ray {
    glm::dvec3 o, d;  // d is unit length
};

class Camera {
public:
    Camera() = default;
    Camera(const glm::dvec3 &position, const glm::dvec3 &look_at, const glm::dvec3 &up, double vfov_degrees,
           int width, int height);

    // Ray through image point (x, y) in pixel units (x right, y down; pixel centres at +0.5).
    Ray ray(double x, double y) const;
    // Image point (x, y) of a world point and its depth along forward; false if behind.
    bool project(const glm::dvec3 &p, double &x, double &y, double &depth) const;
    // Solid angle of the centre pixel (2 tan(fov/2) / H)^2: the LOD "smaller than a pixel" test.
    double pixel_solid_angle() const { return pixel_angle_ * pixel_angle_; }
    // Focal length in pixels: the Jacobian scale of the projection.
    double focal_pixels() const { return 1.0 / pixel_angle_; }

    glm::dvec3 position{0.0}, forward{0, 0, -1}, right{1, 0, 0}, up{0, 1, 0};
    double vfov_degrees = 45;
    int width = 64, height = 64;

private:
    double tan_half_ = 0.41421356237309503;
    double pixel_angle_ = 2 * 0.41421356237309503 / 64;
};

}  // namespace vp
