#include "util/linalg.h"
#include "util/test_draws.h"

#include <gtest/gtest.h>

#include <random>

using namespace vp;

namespace {
Sym3 random_spd(std::mt19937_64 &rng) {
    std::uniform_real_distribution<double> u(-1, 1);
    dmat3 a = draw_dmat3([&] { return u(rng); });
    return Sym3::from_mat(a * glm::transpose(a)) + Sym3::identity(1e-3);
}
}  // namespace

TEST(Linalg, CholeskyInverseAndLogDet) {
    std::mt19937_64 rng(1);
    for (int t = 0; t < 100; ++t) {
        Sym3 s = random_spd(rng);
        Cholesky c(s);
        ASSERT_TRUE(c.ok);
        EXPECT_NEAR(c.log_det(), std::log(s.det()), 1e-9);
        dmat3 id = s.mat() * c.inverse().mat();
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) EXPECT_NEAR(id[i][j], i == j ? 1.0 : 0.0, 1e-8);
        glm::dvec3 d(0.3, -0.2, 0.9);
        EXPECT_NEAR(c.mahalanobis2(d), glm::dot(d, c.inverse().mul(d)), 1e-8);
    }
}

TEST(Linalg, RejectsIndefinite) {
    EXPECT_FALSE(is_positive_definite({1, 2, 0, 1, 0, 1}));
    EXPECT_FALSE(is_positive_definite({0, 0, 0, 1, 0, 1}));
    EXPECT_FALSE(is_positive_definite({NAN, 0, 0, 1, 0, 1}));
    EXPECT_TRUE(is_positive_definite(Sym3::identity()));
}

TEST(Linalg, EigenReconstructsAndQuaternionMatches) {
    std::mt19937_64 rng(2);
    for (int t = 0; t < 100; ++t) {
        Sym3 s = random_spd(rng);
        Eigen3 e(s);
        EXPECT_LE(e.values[0], e.values[1]);
        EXPECT_LE(e.values[1], e.values[2]);
        EXPECT_NEAR(glm::determinant(e.vectors), 1.0, 1e-9);
        dmat3 d(0.0);
        for (int i = 0; i < 3; ++i) d[i][i] = e.values[i];
        dmat3 r = e.vectors * d * glm::transpose(e.vectors);
        Sym3 back = Sym3::from_mat(r);
        for (int i = 0; i < 6; ++i) EXPECT_NEAR(back.data()[i], s.data()[i], 1e-9);
        // The 3DGS build_rotation of the quaternion must give back the eigenvectors.
        glm::dvec4 q = quaternion_from_rotation(e.vectors);
        double w = q[0], x = q[1], y = q[2], z = q[3];
        dmat3 R;  // R[col][row]
        R[0][0] = 1 - 2 * (y * y + z * z);
        R[1][0] = 2 * (x * y - w * z);
        R[2][0] = 2 * (x * z + w * y);
        R[0][1] = 2 * (x * y + w * z);
        R[1][1] = 1 - 2 * (x * x + z * z);
        R[2][1] = 2 * (y * z - w * x);
        R[0][2] = 2 * (x * z - w * y);
        R[1][2] = 2 * (y * z + w * x);
        R[2][2] = 1 - 2 * (x * x + y * y);
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) EXPECT_NEAR(R[i][j], e.vectors[i][j], 1e-9);
    }
}
