#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "splat/controls.h"

using namespace vp;

namespace {
Camera start() { return Camera({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 40.0, 64, 48); }

void expect_target_centred(const CameraControl &c) {
    double x, y, depth;
    ASSERT_TRUE(c.camera().project(c.target(), x, y, depth));
    EXPECT_NEAR(x, 32, 1e-6);
    EXPECT_NEAR(y, 24, 1e-6);
}
}  // namespace

TEST(SplatControls, OrbitKeepsDistanceAndTarget) {
    CameraControl c(start(), {0, 0, 0});
    c.rotate(120, -45);
    EXPECT_NEAR(c.distance(), 5, 1e-9);
    expect_target_centred(c);
    // Dragging right turns the view left about the orbit axis: the camera moves to -x.
    CameraControl d(start(), {0, 0, 0});
    d.rotate(100, 0);
    EXPECT_LT(d.camera().position.x, -1);
    EXPECT_NEAR(d.camera().position.y, 0, 1e-9);
}

TEST(SplatControls, FullTurnReturnsAndPolesAreAvoided) {
    CameraControl c(start(), {0, 0, 0});
    double px = 2 * M_PI / 0.005;  // one full turn at 0.005 rad per pixel
    c.rotate(px, 0);
    EXPECT_NEAR(glm::length(c.camera().position - glm::dvec3(0, 0, 5)), 0, 1e-6);
    c.rotate(0, 1e5);  // far past the pole
    Camera cam = c.camera();
    EXPECT_LT(std::fabs(glm::dot(cam.forward, glm::dvec3(0, 1, 0))), 1.0);
    EXPECT_TRUE(std::isfinite(cam.right.x));
    expect_target_centred(c);
}

TEST(SplatControls, ZoomPanAndFly) {
    CameraControl c(start(), {0, 0, 0});
    c.zoom(2);
    EXPECT_NEAR(c.distance(), 5 * 0.81, 1e-9);
    // Panning by the image width moves the target out of view horizontally, not in depth.
    glm::dvec3 t0 = c.target();
    c.pan(10, 0);
    EXPECT_LT(c.target().x, t0.x);
    EXPECT_NEAR(c.target().z, t0.z, 1e-12);
    expect_target_centred(c);

    c.set_mode(CameraControl::Mode::Fly);
    glm::dvec3 p0 = c.camera().position;
    c.move(1, 0, 0, 0.5);  // half a second forward at the starting speed (5 units/s)
    EXPECT_NEAR(glm::length(c.camera().position - p0), 2.5, 1e-9);
    EXPECT_LT(c.camera().position.z, p0.z);
    c.zoom(1);
    EXPECT_NEAR(c.speed(), 5 * 1.25, 1e-9);
    c.rotate(50, 0);  // fly mode turns the head: the position stays
    glm::dvec3 p1 = c.camera().position;
    c.rotate(0, 20);
    EXPECT_NEAR(glm::length(c.camera().position - p1), 0, 1e-12);
    c.reset();
    EXPECT_NEAR(glm::length(c.camera().position - glm::dvec3(0, 0, 5)), 0, 1e-12);
}

TEST(SplatControls, OptionsReproduceTheView) {
    CameraControl c(start(), {0, 0, 0});
    c.rotate(33, 12);
    c.set_viewport(80, 60);
    std::string o = c.options();
    double p[3], l[3], u[3], fov;
    int w, h;
    ASSERT_EQ(std::sscanf(o.c_str(),
                          "--camera-pos %lf,%lf,%lf --look-at %lf,%lf,%lf --up %lf,%lf,%lf --fov %lf "
                          "--size %dx%d",
                          &p[0], &p[1], &p[2], &l[0], &l[1], &l[2], &u[0], &u[1], &u[2], &fov, &w, &h),
              12)
        << o;
    Camera again({p[0], p[1], p[2]}, {l[0], l[1], l[2]}, {u[0], u[1], u[2]}, fov, w, h);
    Camera now = c.camera();
    EXPECT_NEAR(glm::length(again.forward - now.forward), 0, 1e-7);
    EXPECT_NEAR(glm::length(again.up - now.up), 0, 1e-7);
    EXPECT_EQ(w, 80);
    EXPECT_EQ(h, 60);
}
