#include "scene/lights.h"

#include <cmath>

#include <gtest/gtest.h>

#include "util/sampling.h"

namespace vp {
namespace {

double deg_cos(double d) { return std::cos(d * kPi / 180.0); }

TEST(Lights, SpotProfileIsSampledInProportionToIntensity) {
    Light l;
    l.type = LightType::Spot;
    l.position = {1, 2, 3};
    l.direction = glm::normalize(glm::dvec3(1, -1, 0));
    l.cone_angle = 30;
    l.falloff_start = 20;
    l.power = Rgb(5);
    // Fraction of emitted power within `deg` of the axis = integral of the profile over
    // cos in [cos deg, 1] / integral over the cone. Integrate the profile numerically.
    auto integral = [&](double c_lo) {
        const int n = 20000;
        double s = 0;
        for (int i = 0; i < n; ++i) {
            double c = c_lo + (1 - c_lo) * (i + 0.5) / n;
            s += l.spot_falloff(c) * (1 - c_lo) / n;
        }
        return s;
    };
    double total = integral(deg_cos(30));
    Rng rng(5, 0);
    const int n = 200000;
    int within10 = 0, within25 = 0;
    for (int i = 0; i < n; ++i) {
        Emission e = sample_light(l, SpotCone(l), rng);
        ASSERT_EQ(e.origin, l.position);
        ASSERT_EQ(e.power, l.power);
        double c = glm::dot(e.dir, l.direction);
        ASSERT_GE(c, deg_cos(30) - 1e-12);
        within10 += c >= deg_cos(10);
        within25 += c >= deg_cos(25);
    }
    for (auto [count, deg] : {std::pair{within10, 10.0}, std::pair{within25, 25.0}}) {
        double p = integral(deg_cos(deg)) / total, se = std::sqrt(p * (1 - p) / n);
        EXPECT_NEAR(double(count) / n, p, 5 * se) << deg << " degrees";
    }
    // The intensity integrates to the power: 2 pi * integral over cos of I.
    const int m = 20000;
    double flux = 0;
    for (int i = 0; i < m; ++i) {
        double c = -1 + 2.0 * (i + 0.5) / m, s = std::sqrt(1 - c * c);
        glm::dvec3 w = Frame(l.direction).to_world({s, 0, c});
        flux += l.intensity(w).x * 2 * kPi * 2.0 / m;
    }
    EXPECT_NEAR(flux, 5.0, 1e-3);
}

TEST(Lights, AreaAndBeamEmission) {
    Rng rng(9, 1);
    Light rect;
    rect.type = LightType::Rectangle;
    rect.position = {0, 3, 0};
    rect.edge_u = {2, 0, 0};
    rect.edge_v = {0, 0, 1};  // u x v = -y: shines down
    double cos_sum = 0;
    const int n = 100000;
    for (int i = 0; i < n; ++i) {
        Emission e = sample_light(rect, SpotCone(rect), rng);
        // Just off the surface on its emitting side: the light is geometry (scene v2).
        ASSERT_LT(e.origin.y, 3);
        ASSERT_GT(e.origin.y, 3 - 1e-4);
        ASSERT_LE(std::fabs(e.origin.x), 1.0);
        ASSERT_LE(std::fabs(e.origin.z), 0.5);
        ASSERT_LT(e.dir.y, 0);
        cos_sum += -e.dir.y;
    }
    EXPECT_NEAR(cos_sum / n, 2.0 / 3.0, 5 * std::sqrt(1.0 / 18 / n));  // Lambertian: E[cos] = 2/3
    Light beam;
    beam.type = LightType::Directional;
    beam.position = {1, 1, 1};
    beam.direction = glm::normalize(glm::dvec3(0, 0, -1));
    beam.radius = 0.5;
    double r2 = 0;
    for (int i = 0; i < n; ++i) {
        Emission e = sample_light(beam, SpotCone(beam), rng);
        ASSERT_EQ(e.dir, beam.direction);
        ASSERT_NEAR(e.origin.z, 1, 1e-12);
        r2 += glm::dot(e.origin - beam.position, e.origin - beam.position);
    }
    EXPECT_NEAR(r2 / n, 0.125, 5 * 0.25 / std::sqrt(12.0 * n));  // uniform disc: E[r^2] = R^2/2
}

TEST(Lights, IncidenceMatchesAnalyticIrradiance) {
    Rng rng(3, 3);
    Light point;
    point.position = {0, 2, 0};
    point.power = Rgb(4 * kPi);  // intensity 1 W/sr
    LightIncidence li = sample_incidence(point, {0, 0, 0}, rng);
    EXPECT_NEAR(li.irradiance.x, 0.25, 1e-12);
    EXPECT_NEAR(li.wi.y, 1.0, 1e-12);
    EXPECT_NEAR(li.dist, 2.0, 1e-12);
    // A square light of side 2 facing down, 1 above the point. On-axis irradiance under a
    // Lambertian rectangle of radiance L, half sides a, b at height h (four corner view
    // factors): E = 2 L [A/sqrt(1+A^2) atan(B/sqrt(1+A^2)) + B/sqrt(1+B^2) atan(A/sqrt(1+B^2))],
    // A = a/h, B = b/h.
    Light rect;
    rect.type = LightType::Rectangle;
    rect.position = {0, 1, 0};
    rect.edge_u = {2, 0, 0};
    rect.edge_v = {0, 0, 2};    // u x v = -y
    rect.power = Rgb(kPi * 4);  // radiance 1
    double e = 0, e2 = 0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
        LightIncidence s = sample_incidence(rect, {0, 0, 0}, rng);
        double v = s.irradiance.x * s.wi.y;  // receiver faces up
        e += v;
        e2 += v * v;
    }
    double exact = 2 * 2 * (1 / std::sqrt(2.0)) * std::atan(1 / std::sqrt(2.0));
    double se = std::sqrt((e2 / n - (e / n) * (e / n)) / n);
    EXPECT_NEAR(e / n, exact, 5 * se) << "se " << se;
    EXPECT_LT(se, 0.002 * exact);
    // A sphere light far away looks like a point of intensity P / (4 pi)... times 1 (a
    // Lambertian sphere's intensity is P / (4 pi) in every direction).
    Light sph;
    sph.type = LightType::Sphere;
    sph.position = {10, 0, 0};
    sph.radius = 0.1;
    sph.power = Rgb(4 * kPi);
    e = e2 = 0;
    for (int i = 0; i < n; ++i) {
        double v = sample_incidence(sph, {0, 0, 0}, rng).irradiance.x;
        e += v;
        e2 += v * v;
    }
    // The exact value for a sphere of radius r seen from distance D is P/(4 pi) / D^2 too
    // (Lambertian sphere = point of the same power, outside it).
    se = std::sqrt((e2 / n - (e / n) * (e / n)) / n);
    EXPECT_NEAR(e / n, 0.01, 5 * se + 1e-12) << "se " << se;
    Light beam;
    beam.type = LightType::Directional;
    beam.position = {0, 5, 0};
    beam.direction = {0, -1, 0};
    beam.radius = 1;
    beam.power = Rgb(kPi);
    EXPECT_NEAR(sample_incidence(beam, {0.5, 0, 0.5}, rng).irradiance.x, 1.0, 1e-12);
    EXPECT_EQ(sample_incidence(beam, {1.5, 0, 0}, rng).irradiance.x, 0.0);
    EXPECT_EQ(sample_incidence(beam, {0, 6, 0}, rng).irradiance.x, 0.0);
}

TEST(Lights, SamplerDividesBySelectionProbability) {
    std::vector<Light> ls(3);
    ls[0].power = Rgb(1);
    ls[1].power = Rgb(0);
    ls[2].power = Rgb(3, 3, 6);
    LightSampler s(ls);
    EXPECT_NEAR(s.probability(0), 0.2, 1e-12);
    EXPECT_EQ(s.probability(1), 0.0);
    EXPECT_NEAR(s.probability(2), 0.8, 1e-12);
    Rng rng(1, 2);
    Rgb sum(0.0), sum2(0.0);
    const int n = 100000;
    int zero = 0, first = 0;
    for (int i = 0; i < n; ++i) {
        Emission e = s.sample(rng);
        zero += e.light == 1;
        first += e.light == 0;
        sum += e.power;
        sum2 += e.power * e.power;
    }
    EXPECT_EQ(zero, 0);
    // The emitted power is unbiased per channel: sum of light powers (4, 4, 7), within 5
    // standard errors of the mean measured from the same draws (a biased weight such as
    // 1/p of the wrong light or no division at all is off by hundreds).
    for (int c = 0; c < 3; ++c) {
        double mean = sum[c] / n, se = std::sqrt((sum2[c] / n - mean * mean) / n);
        EXPECT_NEAR(mean, c == 2 ? 7.0 : 4.0, 5 * se) << "channel " << c << ", se " << se;
        EXPECT_LT(se, 0.005);
    }
    // Light 0 is drawn with probability 0.2 (binomial standard error 0.00126).
    EXPECT_NEAR(double(first) / n, 0.2, 5 * std::sqrt(0.2 * 0.8 / n));
    EXPECT_TRUE(LightSampler(std::vector<Light>(1, Light{"", LightType::Point, Rgb(0)})).empty());
}

}  // namespace
}  // namespace vp
