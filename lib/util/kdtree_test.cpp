#include "util/kdtree.h"
#include "util/test_draws.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

using namespace vp;

TEST(KdTree, KnnMatchesBruteForceWithDuplicates) {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<float> u(-1, 1);
    std::vector<glm::vec3> pts(5000);
    for (auto &p : pts) p = {u(rng), u(rng), 0.1f * u(rng)};
    for (int i = 0; i < 300; ++i) pts[size_t(i) * 7] = pts[3];  // many coincident points
    PointKdTree kd(pts, 6);
    std::vector<PointKdTree::Neighbour> got;
    for (int q = 0; q < 200; ++q) {
        glm::vec3 x = q % 3 ? draw_vec3<float>([&] { return u(rng); }) : pts[size_t(q) * 11];
        for (uint32_t k : {1u, 5u, 40u}) {
            kd.knn(x, k, got);
            std::vector<PointKdTree::Neighbour> all;
            for (uint32_t i = 0; i < pts.size(); ++i) {
                glm::vec3 d = pts[i] - x;
                all.push_back({glm::dot(d, d), i});
            }
            std::sort(all.begin(), all.end());
            ASSERT_EQ(got.size(), k);
            for (uint32_t j = 0; j < k; ++j) {
                EXPECT_EQ(got[j].index, all[j].index) << "query " << q << " k " << k << " rank " << j;
                EXPECT_EQ(got[j].dist2, all[j].dist2);
            }
        }
    }
}

TEST(KdTree, RadiusLimitAndSmallSets) {
    std::vector<glm::vec3> pts = {{0, 0, 0}, {1, 0, 0}, {3, 0, 0}};
    PointKdTree kd(pts, 1);
    std::vector<PointKdTree::Neighbour> got;
    kd.knn({0.1f, 0, 0}, 10, got, 4.0f);  // only the points within distance 2
    ASSERT_EQ(got.size(), 2u);
    EXPECT_EQ(got[0].index, 0u);
    EXPECT_EQ(got[1].index, 1u);
    PointKdTree empty(std::vector<glm::vec3>{});
    empty.knn({0, 0, 0}, 3, got);
    EXPECT_TRUE(got.empty());
    // Every point appears exactly once in tree order, and node ranges nest.
    std::vector<uint32_t> ord = kd.order();
    std::sort(ord.begin(), ord.end());
    EXPECT_EQ(ord, (std::vector<uint32_t>{0, 1, 2}));
    for (const auto &n : kd.nodes())
        if (!n.is_leaf()) {
            EXPECT_EQ(kd.nodes()[n.left].begin, n.begin);
            EXPECT_EQ(kd.nodes()[n.right].end, n.end);
            EXPECT_EQ(kd.nodes()[n.left].end, kd.nodes()[n.right].begin);
        }
}

TEST(KdTree, WithinMatchesBruteForceAndGivesUpPastTheLimit) {
    std::mt19937_64 rng(4);
    std::uniform_real_distribution<float> u(-1, 1);
    std::vector<glm::vec3> pts(3000);
    for (auto &p : pts) p = {u(rng), u(rng), 0.2f * u(rng)};
    PointKdTree kd(pts, 5);
    std::vector<PointKdTree::Hit> got;
    for (int q = 0; q < 100; ++q) {
        const glm::vec3 x = draw_vec3<float>([&] { return u(rng); });
        const float r2 = 0.002f * float(q + 1);
        ASSERT_TRUE(kd.within(x, r2, got));
        std::vector<uint32_t> want, have;
        for (uint32_t i = 0; i < pts.size(); ++i) {
            const glm::vec3 d = pts[i] - x;
            if (glm::dot(d, d) < r2) want.push_back(i);
        }
        for (const auto &h : got) {
            have.push_back(h.index);
            ASSERT_EQ(kd.order()[h.slot], h.index);
            const glm::vec3 d = pts[h.index] - x;
            EXPECT_EQ(h.dist2, glm::dot(d, d));
        }
        std::sort(have.begin(), have.end());
        EXPECT_EQ(have, want) << "query " << q;
        if (want.size() > 10) {
            EXPECT_FALSE(kd.within(x, r2, got, 10));
        }
    }
}
