#include "scene/materials.h"

#include <cmath>

#include <gtest/gtest.h>

namespace vp {
namespace {

const double kDeg = 3.14159265358979323846 / 180.0;

TEST(Fresnel, KnownValues) {
    // Normal incidence: ((n1 - n2) / (n1 + n2))^2.
    EXPECT_NEAR(fresnel_dielectric(1.0, 1.0 / 1.5), 0.04, 1e-12);
    EXPECT_NEAR(fresnel_dielectric(1.0, 1.5), 0.04, 1e-12);
    // 45 degrees air -> glass: Rs = 0.092013, Rp = 0.008466 (Hecht's tables), mean 0.050240.
    EXPECT_NEAR(fresnel_dielectric(std::cos(45 * kDeg), 1.0 / 1.5), 0.0502399, 1e-6);
    // Brewster's angle tan(theta) = n: only the s-polarised half reflects.
    double tb = std::atan(1.5), ti = std::asin(std::sin(tb) / 1.5);
    double rs = std::sin(ti - tb) / std::sin(ti + tb);
    EXPECT_NEAR(fresnel_dielectric(std::cos(tb), 1.0 / 1.5), 0.5 * rs * rs, 1e-12);
    // Total internal reflection beyond the critical angle asin(1/1.5) = 41.81 degrees.
    EXPECT_EQ(fresnel_dielectric(std::cos(41.9 * kDeg), 1.5), 1.0);
    EXPECT_LT(fresnel_dielectric(std::cos(41.7 * kDeg), 1.5), 1.0);
    // Grazing incidence reflects everything.
    EXPECT_NEAR(fresnel_dielectric(0.0, 1.0 / 1.5), 1.0, 1e-12);
}

TEST(Fresnel, ReciprocalAcrossTheBoundary) {
    for (double deg = 0; deg < 89; deg += 7) {
        double ci = std::cos(deg * kDeg), st = std::sin(deg * kDeg) / 1.33;
        double ct = std::sqrt(1 - st * st);
        EXPECT_NEAR(fresnel_dielectric(ci, 1.0 / 1.33), fresnel_dielectric(ct, 1.33), 1e-12) << deg;
    }
}

TEST(Specular, ReflectAndRefractFollowSnell) {
    glm::dvec3 n(0, 0, 1);
    glm::dvec3 d = glm::normalize(glm::dvec3(std::sin(45 * kDeg), 0, -std::cos(45 * kDeg)));
    glm::dvec3 r = reflect(d, n);
    EXPECT_NEAR(r.x, d.x, 1e-15);
    EXPECT_NEAR(r.z, -d.z, 1e-15);
    glm::dvec3 t;
    ASSERT_TRUE(refract(d, n, 1.0 / 1.5, t));
    EXPECT_NEAR(std::asin(t.x) / kDeg, 28.1255057, 1e-6);  // asin(sin 45 / 1.5)
    EXPECT_LT(t.z, 0);
    EXPECT_NEAR(glm::length(t), 1.0, 1e-15);
    // Back out of the glass: the original direction.
    glm::dvec3 back;
    ASSERT_TRUE(refract(t, n, 1.5, back));
    EXPECT_NEAR(back.x, d.x, 1e-12);
    EXPECT_NEAR(back.z, d.z, 1e-12);
    // Beyond the critical angle there is no transmitted ray.
    glm::dvec3 steep = glm::normalize(glm::dvec3(std::sin(50 * kDeg), 0, -std::cos(50 * kDeg)));
    EXPECT_FALSE(refract(steep, n, 1.5, t));
}

}  // namespace
}  // namespace vp
